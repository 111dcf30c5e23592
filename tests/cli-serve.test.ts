/**
 * `tdcn-retarget stream --serve PORT` and its WebSocket server (src/cli/ws-server.ts), with a minimal client
 * (tests/helpers/ws-client.ts; Node 20 has no globalThis.WebSocket): the handshake, ping, close and protocol
 * violations; the feed's messages equal the stdout output (header first, one frame line per message); pacing at
 * the source's rate; a late client gets the header and the frames from then on; end of input closes with 1000.
 */
import { spawn, spawnSync, type ChildProcess } from 'node:child_process';
import net from 'node:net';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { afterEach, describe, expect, it } from 'vitest';
import { acceptKey, encodeFrame, startWsServer, type WsServer } from '../src/cli/ws-server.js';
import { dataFile } from './helpers/data.js';
import { connectWs } from './helpers/ws-client.js';

const ROOT = join(import.meta.dirname, '..');
const CLI = ['--import', 'tsx', join(ROOT, 'src/cli/main.ts')];

/** A BVH text of `n` frames of LAFAN1 test.bvh from frame `from`, at 30 fps exactly. */
function clip(n: number, from: number): string {
  const t = readFileSync(dataFile('test.bvh'), 'utf8').split(/\r?\n/);
  const ft = t.findIndex((l) => l.startsWith('Frame Time'));
  const header = t.slice(0, ft + 1).map((l) => (l.startsWith('Frames:') ? `Frames: ${n}` : l.startsWith('Frame Time') ? 'Frame Time: 0.03333333333333333' : l));
  return [...header, ...t.slice(ft + 1).filter((l) => l.trim()).slice(from, from + n)].join('\n') + '\n';
}

/** The stdout output of `stream` split into its header (up to Frame Time) and frame lines. */
function stdoutStream(input: string, args: string[]): { header: string; frames: string[] } {
  const r = spawnSync(process.execPath, [...CLI, 'stream', '-q', ...args], { input, encoding: 'utf8', cwd: ROOT });
  expect(r.status, r.stderr).toBe(0);
  const lines = r.stdout.replace(/\n$/, '').split('\n');
  const ft = lines.findIndex((l) => l.startsWith('Frame Time'));
  return { header: lines.slice(0, ft + 1).join('\n'), frames: lines.slice(ft + 1) };
}

const children: ChildProcess[] = [];
const servers: WsServer[] = [];
afterEach(async () => {
  for (const c of children.splice(0)) if (c.exitCode === null) c.kill('SIGKILL');
  for (const s of servers.splice(0)) await s.close();
});

/** `stream --serve 0 ...` as a child; resolves with the port it printed. */
async function serve(args: string[], input: string | null): Promise<{ child: ChildProcess; port: number; err: () => string; exit: Promise<number | null> }> {
  const child = spawn(process.execPath, [...CLI, 'stream', '--serve', '0', ...args], { cwd: ROOT, stdio: ['pipe', 'pipe', 'pipe'] });
  children.push(child);
  let err = '', out = '';
  child.stderr!.setEncoding('utf8').on('data', (d: string) => { err += d; });
  child.stdout!.setEncoding('utf8').on('data', (d: string) => { out += d; });
  const exit = new Promise<number | null>((r) => child.on('close', r));
  if (input !== null) { child.stdin!.write(input); child.stdin!.end(); }
  const t0 = Date.now();
  for (;;) {
    const m = /serving ws:\/\/127\.0\.0\.1:(\d+)\//.exec(err);
    if (m) {
      expect(out).toBe(''); // with --serve nothing goes to stdout
      return { child, port: Number(m[1]), err: () => err, exit };
    }
    if (child.exitCode !== null || Date.now() - t0 > 60_000) throw new Error(`no "serving" line:\n${err}`);
    await new Promise((r) => setTimeout(r, 50));
  }
}

describe('WebSocket server (RFC 6455)', () => {
  it('handshake, ping -> pong, close echoed; binds 127.0.0.1 only', async () => {
    const s = await startWsServer({ port: 0, onConnect: (c) => c.send('hello') });
    servers.push(s);
    expect(acceptKey('dGhlIHNhbXBsZSBub25jZQ==')).toBe('s3pPLMBiTxaQ9kYGzzhZRbK+xOo='); // RFC 6455 section 1.3
    const c = await connectWs(s.port);
    await c.until((m) => m.length === 1);
    expect(c.messages).toEqual(['hello']);
    c.send(9, Buffer.from('are you there'));
    await new Promise((r) => setTimeout(r, 200));
    expect(c.pongs).toEqual(['are you there']);
    const big = 'x'.repeat(70_000); // a 64-bit length
    s.broadcast(big);
    await c.until((m) => m.length === 2);
    expect(c.messages[1]).toBe(big);
    const code = Buffer.alloc(2); code.writeUInt16BE(1000);
    c.send(8, code);
    await c.ended;
    expect(c.closed?.code).toBe(1000);
    for (let i = 0; i < 50 && s.clients.size; i++) await new Promise((r) => setTimeout(r, 20));
    expect(s.clients.size).toBe(0);
    // not on another interface: the server is bound to loopback (connecting to a non-loopback address is refused)
    const addrs = Object.values((await import('node:os')).networkInterfaces()).flat().filter((a) => a && a.family === 'IPv4' && !a.internal);
    for (const a of addrs.slice(0, 1)) {
      const ok = await new Promise<boolean>((r) => { const k = net.connect(s.port, a!.address); k.on('connect', () => { k.destroy(); r(true); }); k.on('error', () => r(false)); });
      expect(ok).toBe(false);
    }
  });

  it('protocol violations close with 1002; a plain HTTP request gets 426', async () => {
    const s = await startWsServer({ port: 0 });
    servers.push(s);
    const c = await connectWs(s.port);
    c.raw(encodeFrame(1, Buffer.from('unmasked'))); // a client frame without a mask
    await c.ended;
    expect(c.closed).toEqual({ code: 1002, reason: 'client frames must be masked' });
    const c2 = await connectWs(s.port);
    c2.raw(Buffer.from([0x83, 0x80, 1, 2, 3, 4])); // opcode 3 is reserved
    await c2.ended;
    expect(c2.closed?.code).toBe(1002);
    const res = await fetch(`http://127.0.0.1:${s.port}/`);
    expect(res.status).toBe(426);
    await res.text();
  });
});

describe('tdcn-retarget stream --serve', () => {
  it('the feed is the stdout output: the header, then one frame line per message; end of input closes with 1000', async () => {
    const input = clip(60, 400);
    const want = stdoutStream(input, ['--target', 'child', '--lookahead', '10']);
    const s = await serve(['--target', 'child', '--lookahead', '10', '--pace', 'none', '--wait-client'], input);
    const c = await connectWs(s.port);
    await c.ended;
    expect(await s.exit, s.err()).toBe(0);
    expect(c.messages[0]).toBe(want.header);
    expect(c.messages.slice(1)).toEqual(want.frames);
    expect(want.frames.length).toBe(60);
    expect(c.closed).toEqual({ code: 1000, reason: 'end of input' });
    expect(s.err()).toMatch(/60 frames sent/);
  }, 120_000);

  it('paced at the source rate by default; a late client gets the header, then the frames from then on', async () => {
    const input = clip(75, 100); // 2.5 s at 30 fps
    const want = stdoutStream(input, ['--target', 'child', '--method', 'copy']);
    const s = await serve(['--target', 'child', '--method', 'copy'], input);
    const first = await connectWs(s.port);
    const times: number[] = [];
    const seen = setInterval(() => { while (times.length < first.messages.length) times.push(performance.now()); }, 5);
    await new Promise((r) => setTimeout(r, 1000));
    const late = await connectWs(s.port);
    await Promise.all([first.ended, late.ended]);
    clearInterval(seen);
    expect(await s.exit, s.err()).toBe(0);
    // the first client came early: it may have missed the first few frames, never the end
    const k = want.frames.indexOf(first.messages[1]);
    expect(first.messages[0]).toBe(want.header);
    expect(first.messages.slice(1)).toEqual(want.frames.slice(k));
    // paced: the frames it saw span about their own duration (30 fps), not a burst
    const n = first.messages.length - 1;
    const span = times[times.length - 1] - times[1];
    expect(span).toBeGreaterThan(((n - 1) / 30) * 1000 * 0.8);
    // the late client: the header first, then a contiguous tail of the frames, to the last
    expect(late.messages[0]).toBe(want.header);
    const tail = late.messages.slice(1);
    expect(tail.length).toBeGreaterThan(10);
    expect(tail.length).toBeLessThan(n);
    expect(tail).toEqual(want.frames.slice(want.frames.length - tail.length));
    expect(late.closed?.code).toBe(1000);
  }, 120_000);

  it('refuses a bad port, and --pace without --serve', () => {
    const r = spawnSync(process.execPath, [...CLI, 'stream', '--target', 'child', '--serve', 'http'], { input: '', encoding: 'utf8', cwd: ROOT });
    expect(r.status).toBe(2);
    expect(r.stderr).toMatch(/--serve must be a port number \(0 to 65535\), got 'http'/);
    const r2 = spawnSync(process.execPath, [...CLI, 'stream', '--target', 'child', '--pace', 'none'], { input: '', encoding: 'utf8', cwd: ROOT });
    expect(r2.status).toBe(2);
    expect(r2.stderr).toMatch(/--pace and --wait-client go with --serve PORT/);
  }, 60_000);
});
