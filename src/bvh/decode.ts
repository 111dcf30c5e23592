/**
 * Bytes of a BVH file -> text: UTF-8 (the common case, with or without a byte order mark) or UTF-16 (some
 * Windows exporters), and the size limit of one file.
 */

/**
 * Largest BVH file read (256 MiB). A JavaScript string holds at most about 512 M characters and the values of a
 * file this size already take several times its size in memory; larger files fail at once with this limit named.
 */
export const MAX_BVH_BYTES = 256 * 1024 * 1024;

/** Which text encoding `bytes` is in: a byte order mark decides, else zero bytes between ASCII letters. */
function encodingOf(bytes: Uint8Array): 'utf-8' | 'utf-16le' | 'utf-16be' {
  if (bytes.length >= 2 && bytes[0] === 0xff && bytes[1] === 0xfe) return 'utf-16le';
  if (bytes.length >= 2 && bytes[0] === 0xfe && bytes[1] === 0xff) return 'utf-16be';
  if (bytes.length >= 3 && bytes[0] === 0xef && bytes[1] === 0xbb && bytes[2] === 0xbf) return 'utf-8';
  // No mark: ASCII text in UTF-16 has a zero byte in every pair (odd positions for LE, even for BE).
  const n = Math.min(bytes.length & ~1, 256);
  let oddZero = 0, evenZero = 0;
  for (let i = 0; i < n; i += 2) {
    if (bytes[i] === 0) evenZero++;
    if (bytes[i + 1] === 0) oddZero++;
  }
  const pairs = n / 2;
  if (pairs >= 4 && oddZero >= 0.75 * pairs && evenZero === 0) return 'utf-16le';
  if (pairs >= 4 && evenZero >= 0.75 * pairs && oddZero === 0) return 'utf-16be';
  return 'utf-8';
}

/**
 * Decode the bytes of a BVH file to text. UTF-8 and UTF-16 (either byte order, with or without a byte order
 * mark) are recognised; invalid UTF-8 sequences become U+FFFD (they can only occur in joint names, which stay
 * readable, or in places the parser then reports with their line).
 * @param bytes the whole file
 * @returns the text, without a byte order mark
 */
export function decodeBvhBytes(bytes: Uint8Array): string {
  const enc = encodingOf(bytes);
  if (enc === 'utf-16be') {
    // TextDecoder's 'utf-16be' is not in every runtime's small-icu build: swap to little-endian first.
    const swapped = new Uint8Array(bytes.length & ~1);
    for (let i = 0; i + 1 < bytes.length; i += 2) { swapped[i] = bytes[i + 1]; swapped[i + 1] = bytes[i]; }
    return new TextDecoder('utf-16le').decode(swapped);
  }
  return new TextDecoder(enc).decode(bytes); // drops the byte order mark (ignoreBOM defaults to false)
}
