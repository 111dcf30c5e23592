/**
 * Running the command line in tests: `cliMain` calls the CLI's `main` in this process with stdout and stderr
 * captured (fast: for corpora of many files), `cliSpawn` runs it as a child process exactly as a user would.
 */
import { spawnSync } from 'node:child_process';
import { join } from 'node:path';
import { main } from '../../src/cli/main.js';

/** The repository root. */
export const ROOT = join(import.meta.dirname, '..', '..');

/** What one CLI run printed and returned. */
export interface CliResult { code: number | null; stdout: string; stderr: string }

/** Run `tdcn-retarget ...args` in this process (the same `main` the bin runs), capturing its output. */
export async function cliMain(...args: string[]): Promise<CliResult> {
  const out: string[] = [], err: string[] = [];
  const w1 = process.stdout.write, w2 = process.stderr.write;
  process.stdout.write = ((s: string | Uint8Array) => { out.push(String(s)); return true; }) as typeof process.stdout.write;
  process.stderr.write = ((s: string | Uint8Array) => { err.push(String(s)); return true; }) as typeof process.stderr.write;
  let code: number;
  try {
    code = await main(args);
  } finally {
    process.stdout.write = w1;
    process.stderr.write = w2;
  }
  return { code, stdout: out.join(''), stderr: err.join('') };
}

/** Run `tdcn-retarget ...args` as a child process (through tsx); `shell` wraps it in `bash -c` (for ulimit). */
export function cliSpawn(args: string[], options: { shellPrefix?: string } = {}): CliResult {
  const cmd = [process.execPath, '--import', 'tsx', join(ROOT, 'src/cli/main.ts'), ...args];
  const r = options.shellPrefix
    ? spawnSync('bash', ['-c', `${options.shellPrefix}; exec "$@"`, 'bash', ...cmd], { encoding: 'utf8', cwd: ROOT, maxBuffer: 1 << 30 })
    : spawnSync(cmd[0], cmd.slice(1), { encoding: 'utf8', cwd: ROOT, maxBuffer: 1 << 30 });
  return { code: r.status, stdout: r.stdout, stderr: r.stderr };
}
