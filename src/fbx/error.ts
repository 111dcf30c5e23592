/** The one error an FBX read throws: names the file and the problem in one line. */
export class FbxError extends Error {
  constructor(readonly fileName: string, readonly reason: string) {
    super(`${fileName}: ${reason}`);
    this.name = 'FbxError';
  }
}
