/**
 * A minimal WebSocket client for tests (Node 20 has no `globalThis.WebSocket` without a flag): the RFC 6455
 * handshake (its Sec-WebSocket-Accept checked), server frames parsed (text, close, pong; unmasked, as a server
 * must send them), client frames sent masked, and `raw` for sending bytes that break the protocol on purpose.
 */
import { createHash, randomBytes } from 'node:crypto';
import net from 'node:net';

export interface TestWsClient {
  /** Text messages received so far, in order. */
  messages: string[];
  /** Pong payloads received. */
  pongs: string[];
  /** The server's close frame (code, reason) once it came; null before. */
  closed: { code: number; reason: string } | null;
  /** Resolves when the socket has ended. */
  ended: Promise<void>;
  /** Wait until `pred(messages)` holds (polling), or fail after `ms`. */
  until(pred: (m: string[]) => boolean, ms?: number): Promise<void>;
  /** One masked frame from the client. */
  send(opcode: number, payload?: Buffer): void;
  /** Bytes as they are (to break the protocol). */
  raw(bytes: Buffer): void;
  destroy(): void;
}

export function maskedFrame(opcode: number, payload: Buffer = Buffer.alloc(0)): Buffer {
  const n = payload.length;
  const head = n < 126 ? Buffer.from([0x80 | opcode, 0x80 | n]) : Buffer.from([0x80 | opcode, 0x80 | 126, n >> 8, n & 255]);
  const mask = randomBytes(4);
  const body = Buffer.from(payload);
  for (let i = 0; i < n; i++) body[i] ^= mask[i & 3];
  return Buffer.concat([head, mask, body]);
}

/** Connect to ws://127.0.0.1:port/path; rejects when the handshake fails (with the server's status line). */
export function connectWs(port: number, path = '/'): Promise<TestWsClient> {
  return new Promise((resolve, reject) => {
    const key = randomBytes(16).toString('base64');
    const want = createHash('sha1').update(key + '258EAFA5-E914-47DA-95CA-C5AB0DC85B11').digest('base64');
    const socket = net.connect(port, '127.0.0.1');
    let buf = Buffer.alloc(0);
    let open = false;
    let endResolve!: () => void;
    const client: TestWsClient = {
      messages: [], pongs: [], closed: null,
      ended: new Promise<void>((r) => { endResolve = r; }),
      async until(pred, ms = 30_000) {
        const t0 = Date.now();
        while (!pred(client.messages)) {
          if (Date.now() - t0 > ms) throw new Error(`timed out after ${ms} ms with ${client.messages.length} messages`);
          await new Promise((r) => setTimeout(r, 20));
        }
      },
      send(opcode, payload) { socket.write(maskedFrame(opcode, payload)); },
      raw(bytes) { socket.write(bytes); },
      destroy() { socket.destroy(); },
    };
    socket.on('connect', () => {
      socket.write(`GET ${path} HTTP/1.1\r\nHost: 127.0.0.1:${port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n` +
        `Sec-WebSocket-Key: ${key}\r\nSec-WebSocket-Version: 13\r\n\r\n`);
    });
    socket.on('error', (e) => { if (!open) reject(e); });
    socket.on('close', () => endResolve());
    socket.on('data', (d: Buffer) => {
      buf = Buffer.concat([buf, d]);
      if (!open) {
        const end = buf.indexOf('\r\n\r\n');
        if (end < 0) return;
        const head = buf.subarray(0, end).toString('latin1');
        buf = buf.subarray(end + 4);
        const accept = /sec-websocket-accept:\s*(\S+)/i.exec(head)?.[1];
        if (!/^HTTP\/1\.1 101/.test(head) || accept !== want) { socket.destroy(); reject(new Error(`handshake refused: ${head.split('\r\n')[0]}`)); return; }
        open = true;
        resolve(client);
      }
      for (;;) {
        if (buf.length < 2) return;
        if (buf[1] & 0x80) throw new Error('the server sent a masked frame');
        let len = buf[1] & 0x7f, at = 2;
        if (len === 126) { if (buf.length < 4) return; len = buf.readUInt16BE(2); at = 4; }
        else if (len === 127) { if (buf.length < 10) return; len = Number(buf.readBigUInt64BE(2)); at = 10; }
        if (buf.length < at + len) return;
        const opcode = buf[0] & 0x0f, payload = buf.subarray(at, at + len);
        buf = buf.subarray(at + len);
        if (opcode === 1) client.messages.push(payload.toString('utf8'));
        else if (opcode === 10) client.pongs.push(payload.toString('utf8'));
        else if (opcode === 8) {
          client.closed = { code: payload.length >= 2 ? payload.readUInt16BE(0) : 1005, reason: payload.subarray(2).toString('utf8') };
        }
      }
    });
  });
}
