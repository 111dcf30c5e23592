/**
 * The one error type of the ASF/AMC reader: every problem names the file (the .asf or the .amc) and, where
 * there is one, the 1-based line, so a user can open the file there.
 */

/**
 * A malformed or mismatched ASF/AMC pair.
 *
 * `message` reads `<file>:<line>: <reason>` (or `<file>: <reason>` when no line applies); `line` is 1-based,
 * 0 when the problem is the whole file (e.g. an AMC given where its ASF should be).
 */
export class AsfError extends Error {
  /** The .asf or .amc file the problem is in. */
  readonly fileName: string;
  /** 1-based line number, 0 when no single line is at fault. */
  readonly line: number;
  /** The description without the location prefix. */
  readonly reason: string;

  constructor(fileName: string, line: number, reason: string) {
    const l = Number.isFinite(line) && line >= 1 ? Math.floor(line) : 0;
    super(l ? `${fileName}:${l}: ${reason}` : `${fileName}: ${reason}`);
    this.name = 'AsfError';
    this.fileName = fileName;
    this.line = l;
    this.reason = reason;
  }
}
