/**
 * A binary FBX 7.4 file re-encoded as FBX 7.5 (the same nodes and properties; node record heads with u64
 * end offset, property count and property bytes, 25-byte null records), for the reader's 7.5 path: Blender
 * 3.4 writes 7.4 only.
 */

const HEAD_74 = 13, HEAD_75 = 25;

/** The 7.5 encoding of a 7.4 binary file. */
export function fbx74To75(bytes: Uint8Array): Uint8Array {
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (view.getUint32(23, true) >= 7500) throw new Error('already FBX 7.5 or later');
  const parts: Uint8Array[] = [];
  let length = 0;
  const push = (b: Uint8Array) => { parts.push(b); length += b.length; };
  /** Re-encode the records from `at` up to a null record or `stop`; returns where the input ended. */
  const records = (at: number, stop: number): number => {
    while (at < stop) {
      const end = view.getUint32(at, true), count = view.getUint32(at + 4, true), propBytes = view.getUint32(at + 8, true);
      const nameLen = bytes[at + 12];
      if (end === 0) { push(new Uint8Array(HEAD_75)); return at + HEAD_74; } // null record
      const head = new Uint8Array(HEAD_75 + nameLen), hv = new DataView(head.buffer);
      push(head);
      hv.setBigUint64(8, BigInt(count), true); hv.setBigUint64(16, BigInt(propBytes), true); head[24] = nameLen;
      head.set(bytes.subarray(at + 13, at + 13 + nameLen), 25);
      const propsAt = at + 13 + nameLen;
      push(bytes.slice(propsAt, propsAt + propBytes));
      if (propsAt + propBytes < end) records(propsAt + propBytes, end);
      hv.setBigUint64(0, BigInt(length), true); // end offset: where the output stands after the children
      at = end;
    }
    return at;
  };
  const header = bytes.slice(0, 27);
  new DataView(header.buffer).setUint32(23, 7500, true);
  push(header);
  const after = records(27, bytes.length);
  push(bytes.slice(after)); // footer
  const out = new Uint8Array(length);
  let o = 0;
  for (const p of parts) { out.set(p, o); o += p.length; }
  return out;
}
