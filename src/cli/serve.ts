/**
 * `stream --serve PORT`: the output BVH as a WebSocket feed on 127.0.0.1 (src/cli/ws-server.ts), the message
 * format the page's live input reads: each client gets the header (`HIERARCHY ... Frame Time:`) as its first
 * message, then one frame line per message from the moment it joined.
 *
 * Pacing (`pace: 'source'`, the default): frame k is sent no earlier than k frame times after the first, so a
 * file piped in all at once plays at its own rate instead of arriving in one burst; `frame()` waits for its turn,
 * which holds back the reading of the input (backpressure, no queue). A source slower than its rate (a live
 * feed) is sent as it comes, and the schedule restarts from the late frame rather than catching up in a burst.
 * `pace: 'none'` sends each frame as soon as it is made.
 */
import { startWsServer, type WsServer } from './ws-server.js';

export interface FeedOptions {
  port: number;
  /** Frames per second of the output (the source's). */
  fps: number;
  pace: 'source' | 'none';
  /** Wait for the first client before `header` returns (so nothing is sent to nobody). */
  waitForClient?: boolean;
  /** One line of news for stderr (a client came or went). */
  say(line: string): void;
}

export interface Feed {
  readonly port: number;
  /** The output's header; every client gets it first, late ones included. */
  header(text: string): Promise<void>;
  /** Send one frame line to every client, at its time when paced. */
  frame(line: string): Promise<void>;
  /** End of the output: close every client with 1000 "end of input" and stop listening. */
  end(): Promise<void>;
  /** Stop at once (Ctrl-C): close every client with 1001. */
  abort(): Promise<void>;
}

/** The server, or an error naming the port (in use, not allowed). */
async function listen(o: Parameters<typeof startWsServer>[0]): Promise<WsServer> {
  try {
    return await startWsServer(o);
  } catch (e) {
    const code = (e as NodeJS.ErrnoException).code;
    throw new Error(`--serve ${o.port}: ${code === 'EADDRINUSE' ? 'the port is in use on 127.0.0.1' : code === 'EACCES' ? 'not allowed to listen on this port' : (e as Error).message}`);
  }
}

export async function startFeed(options: FeedOptions): Promise<Feed> {
  let header: string | null = null;
  let firstClient: (() => void) | null = null;
  const hadClient = new Promise<void>((r) => { firstClient = r; });
  const server: WsServer = await listen({
    port: options.port,
    host: '127.0.0.1',
    onConnect: (c) => {
      options.say(`client ${c.remote} connected (${server.clients.size} now)`);
      if (header !== null) c.send(header);
      firstClient?.();
      firstClient = null;
    },
    onDisconnect: (c, code, reason) => {
      options.say(`client ${c.remote} left${code !== null ? ` (${code}${reason ? ` ${reason}` : ''})` : ''} (${server.clients.size} now)`);
    },
  });
  let closing: Promise<void> | null = null;
  const close = (code: number, reason: string): Promise<void> => (closing ??= server.close(code, reason));
  const dt = 1000 / options.fps;
  let due: number | null = null;
  return {
    port: server.port,
    async header(text: string) {
      header = text;
      server.broadcast(text);
      if (options.waitForClient && server.clients.size === 0) {
        options.say('waiting for a client');
        await hadClient;
      }
    },
    async frame(line: string) {
      if (options.pace === 'source') {
        const now = performance.now();
        if (due === null || now > due + dt) due = now; // the first frame, or late: start the schedule here
        if (due > now) await new Promise((r) => setTimeout(r, due! - now));
        due += dt;
      }
      server.broadcast(line);
    },
    end: () => close(1000, 'end of input'),
    abort: () => close(1001, 'the server stopped'),
  };
}
