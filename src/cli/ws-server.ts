/**
 * A minimal WebSocket server (RFC 6455) for `tdcn-retarget stream --serve`: text messages out to every client,
 * nothing in but control frames. Node 20 ships a WebSocket client only behind a flag and no server; this is the
 * part of the protocol a one-way feed needs, instead of a dependency:
 *
 *  - the opening handshake (`GET` with `Upgrade: websocket`, `Sec-WebSocket-Version: 13` and a 16-byte base64
 *    `Sec-WebSocket-Key`; answered with `101` and `Sec-WebSocket-Accept` = base64(sha1(key + GUID))); anything
 *    else gets a plain HTTP error (400, 404 for another path when `path` is given, 426 without an upgrade);
 *  - unmasked text frames out (FIN set, one frame per message; 7, 16 or 64-bit lengths);
 *  - frames in: `ping` is answered with `pong`, `close` with `close` (the client's code echoed) and the socket
 *    ended; data frames from a client are read and dropped (a feed has nothing to hear). Protocol violations
 *    close the connection with 1002 (an unmasked client frame, reserved bits, an unknown opcode, a fragmented or
 *    over-long control frame) or 1009 (a frame over 64 KiB).
 *
 * ```ts
 * const server = await startWsServer({ port: 8765, host: '127.0.0.1', onConnect: (c) => c.send(header) });
 * server.broadcast('0.0 90.1 ...');       // every open client
 * await server.close(1000, 'end of input');
 * ```
 */
import { createHash } from 'node:crypto';
import http from 'node:http';
import type { AddressInfo, Socket } from 'node:net';

const GUID = '258EAFA5-E914-47DA-95CA-C5AB0DC85B11';
/** Largest frame accepted from a client (bytes): control frames are at most 125; data is dropped anyway. */
const MAX_IN = 64 * 1024;

/** The `Sec-WebSocket-Accept` answer to a `Sec-WebSocket-Key` (RFC 6455 section 4.2.2). */
export function acceptKey(key: string): string {
  return createHash('sha1').update(key + GUID).digest('base64');
}

/** One frame's bytes, server to client (never masked). `opcode`: 1 text, 8 close, 9 ping, 10 pong. */
export function encodeFrame(opcode: number, payload: Buffer): Buffer {
  const n = payload.length;
  const head = n < 126 ? Buffer.alloc(2) : n < 65536 ? Buffer.alloc(4) : Buffer.alloc(10);
  head[0] = 0x80 | opcode;
  if (n < 126) head[1] = n;
  else if (n < 65536) { head[1] = 126; head.writeUInt16BE(n, 2); }
  else { head[1] = 127; head.writeBigUInt64BE(BigInt(n), 2); }
  return Buffer.concat([head, payload]);
}

function closePayload(code: number, reason: string): Buffer {
  const r = Buffer.from(reason, 'utf8').subarray(0, 123);
  const b = Buffer.alloc(2 + r.length);
  b.writeUInt16BE(code, 0);
  r.copy(b, 2);
  return b;
}

/** One connected client. */
export interface WsClient {
  /** Send one text message (dropped once the connection is closing). */
  send(text: string): void;
  /** Start the closing handshake (the socket ends when the client answers, or after 2 s). */
  close(code?: number, reason?: string): void;
  readonly open: boolean;
  /** Bytes queued in the socket and not yet sent (a slow client). */
  readonly buffered: number;
  readonly remote: string;
}

export interface WsServerOptions {
  port: number;
  /** Interface to bind; default 127.0.0.1 (loopback only). */
  host?: string;
  /** Accept the upgrade on this path only (default: any path). */
  path?: string;
  /** A client has completed the handshake. */
  onConnect?(client: WsClient): void;
  /** A client is gone (closed by either side, or the socket failed); `code` is the close code when there was one. */
  onDisconnect?(client: WsClient, code: number | null, reason: string): void;
}

export interface WsServer {
  /** The port bound (useful with `port: 0`). */
  readonly port: number;
  readonly clients: ReadonlySet<WsClient>;
  /** Send one text message to every open client. */
  broadcast(text: string): void;
  /** Close every client with `code` and stop listening; resolves when the sockets are gone. */
  close(code?: number, reason?: string): Promise<void>;
}

class Connection implements WsClient {
  open = true;
  private buf: Buffer = Buffer.alloc(0);
  private closeSent = false;
  private closeTimer: ReturnType<typeof setTimeout> | null = null;
  readonly remote: string;
  gone: Promise<void>;
  private resolveGone!: () => void;
  constructor(private readonly socket: Socket, private readonly onGone: (code: number | null, reason: string) => void) {
    this.remote = `${socket.remoteAddress}:${socket.remotePort}`;
    this.gone = new Promise((r) => { this.resolveGone = r; });
    let code: number | null = null, reason = 'the connection dropped';
    socket.setNoDelay(true);
    socket.on('data', (d: Buffer) => {
      const r = this.read(d);
      if (r) { code = r.code; reason = r.reason; }
    });
    socket.on('error', () => { /* 'close' follows */ });
    socket.on('close', () => {
      this.open = false;
      if (this.closeTimer) clearTimeout(this.closeTimer);
      this.onGone(code, reason);
      this.resolveGone();
    });
  }
  get buffered(): number { return this.socket.writableLength; }
  send(text: string): void {
    if (!this.open || this.closeSent) return;
    this.socket.write(encodeFrame(1, Buffer.from(text, 'utf8')));
  }
  close(code = 1000, reason = ''): void {
    if (this.closeSent || this.socket.destroyed) return;
    this.closeSent = true;
    this.socket.write(encodeFrame(8, closePayload(code, reason)));
    this.socket.end();
    // a client that never answers: drop it
    this.closeTimer = setTimeout(() => this.socket.destroy(), 2000);
  }
  /** Parse what arrived; returns the close code and reason when the connection is now closing. */
  private read(d: Buffer): { code: number; reason: string } | null {
    this.buf = this.buf.length ? Buffer.concat([this.buf, d]) : d;
    for (;;) {
      const b = this.buf;
      if (b.length < 2) return null;
      const fin = (b[0] & 0x80) !== 0, rsv = b[0] & 0x70, opcode = b[0] & 0x0f;
      const masked = (b[1] & 0x80) !== 0;
      let len = b[1] & 0x7f, at = 2;
      if (len === 126) { if (b.length < 4) return null; len = b.readUInt16BE(2); at = 4; }
      else if (len === 127) {
        if (b.length < 10) return null;
        const big = b.readBigUInt64BE(2);
        len = big > BigInt(MAX_IN) ? MAX_IN + 1 : Number(big);
        at = 10;
      }
      const control = opcode >= 8;
      if (rsv) return this.fail(1002, 'reserved bits set');
      if (!masked) return this.fail(1002, 'client frames must be masked');
      if (![0, 1, 2, 8, 9, 10].includes(opcode)) return this.fail(1002, `unknown opcode ${opcode}`);
      if (control && (!fin || len > 125)) return this.fail(1002, 'a control frame must be whole and at most 125 bytes');
      if (len > MAX_IN) return this.fail(1009, `frames over ${MAX_IN} bytes are not accepted`);
      if (b.length < at + 4 + len) return null;
      const mask = b.subarray(at, at + 4);
      const payload = Buffer.from(b.subarray(at + 4, at + 4 + len));
      for (let i = 0; i < len; i++) payload[i] ^= mask[i & 3];
      this.buf = b.subarray(at + 4 + len);
      if (opcode === 9) { if (!this.closeSent) this.socket.write(encodeFrame(10, payload)); continue; }
      if (opcode === 8) {
        const code = payload.length >= 2 ? payload.readUInt16BE(0) : 1005;
        const reason = payload.length > 2 ? payload.subarray(2).toString('utf8') : '';
        if (!this.closeSent) {
          this.closeSent = true;
          this.socket.write(encodeFrame(8, payload.length >= 2 ? payload.subarray(0, 2) : Buffer.alloc(0)));
        }
        this.socket.end();
        return { code, reason };
      }
      // data frames (and pongs) from a client: nothing to do
    }
  }
  private fail(code: number, reason: string): { code: number; reason: string } {
    this.buf = Buffer.alloc(0);
    this.socket.pause();
    this.close(code, reason);
    return { code, reason };
  }
}

/** Listen on `host:port` (127.0.0.1 by default); rejects when the port cannot be bound (in use, no permission). */
export async function startWsServer(options: WsServerOptions): Promise<WsServer> {
  const host = options.host ?? '127.0.0.1';
  const clients = new Set<Connection>();
  const http1 = http.createServer((req, res) => {
    res.writeHead(426, { 'Content-Type': 'text/plain', Upgrade: 'websocket', Connection: 'close' });
    res.end('this is a WebSocket feed (ws://): connect with a WebSocket client\n');
  });
  http1.on('upgrade', (req: http.IncomingMessage, socket: Socket) => {
    const refuse = (status: string, why: string): void => {
      socket.end(`HTTP/1.1 ${status}\r\nContent-Type: text/plain\r\nConnection: close\r\nContent-Length: ${Buffer.byteLength(why) + 1}\r\n\r\n${why}\n`);
    };
    const key = req.headers['sec-websocket-key'];
    const url = new URL(req.url ?? '/', 'http://x');
    if (req.method !== 'GET') return refuse('405 Method Not Allowed', 'the handshake must be a GET');
    if (options.path && url.pathname !== options.path) return refuse('404 Not Found', `the feed is at ${options.path}`);
    if (String(req.headers.upgrade).toLowerCase() !== 'websocket') return refuse('400 Bad Request', 'Upgrade must be websocket');
    if (req.headers['sec-websocket-version'] !== '13') {
      socket.end('HTTP/1.1 426 Upgrade Required\r\nSec-WebSocket-Version: 13\r\nContent-Length: 0\r\n\r\n');
      return;
    }
    if (typeof key !== 'string' || Buffer.from(key, 'base64').length !== 16) return refuse('400 Bad Request', 'Sec-WebSocket-Key must be 16 bytes in base64');
    socket.write(`HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Accept: ${acceptKey(key)}\r\n\r\n`);
    const c: Connection = new Connection(socket, (code, reason) => {
      clients.delete(c);
      options.onDisconnect?.(c, code, reason);
    });
    clients.add(c);
    options.onConnect?.(c);
  });
  await new Promise<void>((resolve, reject) => {
    http1.once('error', reject);
    http1.listen(options.port, host, () => { http1.off('error', reject); resolve(); });
  });
  return {
    port: (http1.address() as AddressInfo).port,
    clients,
    broadcast(text: string) { for (const c of clients) c.send(text); },
    async close(code = 1001, reason = 'server going away') {
      const gone = [...clients].map((c) => { c.close(code, reason); return c.gone; });
      await new Promise<void>((r) => http1.close(() => r()));
      await Promise.all(gone);
    },
  };
}
