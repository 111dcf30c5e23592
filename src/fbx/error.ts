/** The one error an FBX read throws: names the file and the problem in one line. */
export class FbxError extends Error {
  /** @param cause the error underneath (a loader's), kept for debugging; not in the message */
  constructor(readonly fileName: string, readonly reason: string, cause?: unknown) {
    super(`${fileName}: ${reason}`, cause === undefined ? undefined : { cause });
    this.name = 'FbxError';
  }
}
