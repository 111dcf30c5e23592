/**
 * The layout of the result JSONs kept in docs/results (the rule scripts/results_json.py writes in Python): one
 * line per row, so a report of hundreds of (clip, target, method) rows is hundreds of lines, not tens of thousands.
 *
 * A container is written on one line when every member is a scalar, or when it is an element of an array of
 * objects (a row of a table); any other container has one member per line, indented by one space a level. The
 * value is the one `JSON.stringify(value)` gives; only the line breaks differ.
 */

const isContainer = (v: unknown): v is object => typeof v === 'object' && v !== null;

/** `value` as JSON text in the one-line-per-row layout (no trailing newline). */
export function resultsJson(value: unknown, indent = 0, inline = false): string {
  if (!isContainer(value)) return JSON.stringify(value) ?? 'null';
  const members = Array.isArray(value)
    ? value.map((v) => [null, v] as const)
    : Object.entries(value).filter(([, v]) => v !== undefined);
  if (inline || members.every(([, v]) => !isContainer(v))) return JSON.stringify(value);
  const rows = Array.isArray(value) && value.every((v) => isContainer(v) && !Array.isArray(v));
  const pad = ' '.repeat(indent + 1);
  const lines = members.map(([k, v]) => `${pad}${k === null ? '' : `${JSON.stringify(k)}: `}${resultsJson(v, indent + 1, rows)}`);
  const [open, close] = Array.isArray(value) ? ['[', ']'] : ['{', '}'];
  return `${open}\n${lines.join(',\n')}\n${' '.repeat(indent)}${close}`;
}
