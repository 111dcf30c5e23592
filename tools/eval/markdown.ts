/**
 * The markdown tables of `npm run evaluate` (tools/eval/evaluate.ts): averages per method, per target and per
 * clip, from the report that tools/eval/core.ts summarises.
 */
import { meanOf, summariseBy, type ClipRow, type MethodSummary } from './core.js';

/** A number for a table: 3 significant digits, '-' for null/NaN. */
export function fmt(x: number | null | undefined, digits = 3): string {
  if (x === null || x === undefined || !Number.isFinite(x)) return '-';
  if (x === 0) return '0';
  const a = Math.abs(x);
  if (a >= 1e4 || a < 1e-3) return x.toExponential(digits - 1);
  return x.toPrecision(digits).replace(/(\.\d*?)0+$/, '$1').replace(/\.$/, '');
}

/** The markdown tables `npm run evaluate` prints: averages per method, per target and per clip. */
export function markdownTables(report: {
  methods: Record<string, MethodSummary>; clips: ClipRow[]; skipped: { file: string; reason: string; method?: string; target?: string }[];
}): string {
  const methods = Object.keys(report.methods);
  const lines: string[] = [];
  lines.push('| method | pairs | MSE_h short | MSE_h long | MSE_h pose | foot skate cm/s (source) | uniform-scale err | cycle err | smoothness | ms / 1k frames |');
  lines.push('|---|---|---|---|---|---|---|---|---|---|');
  for (const m of methods) {
    const s = report.methods[m];
    lines.push(`| ${m} | ${s.pairs} | ${fmt(s.mse_h_short)} | ${fmt(s.mse_h_long)} | ${fmt(s.mse_h_pose)} | ${fmt(s.foot_skate_cm_s)} (${fmt(s.foot_skate_source_cm_s)}) | ${fmt(s.uniform_scale_err)} | ${fmt(s.cycle_err)} | ${fmt(s.smoothness)} | ${s.frames ? fmt((s.ms * 1000) / s.frames) : '-'} |`);
  }
  lines.push('', '| method | foot penetration cm mean / max | below floor frac mean / max | contact height err cm | knee pop deg (source) | knee pop ratio mean / max |');
  lines.push('|---|---|---|---|---|---|');
  for (const m of methods) {
    const s = report.methods[m];
    lines.push(`| ${m} | ${fmt(s.foot_penetration_cm)} / ${fmt(s.foot_penetration_max_cm)} | ${fmt(s.foot_below_floor_frac)} / ${fmt(s.foot_below_floor_frac_max)} | ${fmt(s.contact_height_err_cm)} | ${fmt(s.knee_pop_deg)} (${fmt(s.knee_pop_source_deg)}) | ${fmt(s.knee_pop_ratio)} / ${fmt(s.knee_pop_ratio_max)} |`);
  }
  lines.push('', '| method | self-penetration cm mean / max (source) | frames penetrating | hand-contact err (hip heights) | hand-contact frames |');
  lines.push('|---|---|---|---|---|');
  for (const m of methods) {
    const s = report.methods[m];
    lines.push(`| ${m} | ${fmt(s.self_penetration_cm)} / ${fmt(s.self_penetration_max_cm)} (${fmt(s.self_penetration_source_cm)}) | ${fmt(s.self_penetration_frac)} | ${fmt(s.hand_contact_err)} | ${s.hand_contact_frames} |`);
  }
  lines.push('', '| method | rows | left arm deg mean / max | right arm deg mean / max | left leg deg mean / max | right leg deg mean / max |');
  lines.push('|---|---|---|---|---|---|');
  for (const m of methods) {
    for (const g of ['uniform', 'targets'] as const) {
      const d = report.methods[m].bone_direction?.[g];
      if (!d) continue;
      const cell = (k: keyof typeof d) => `${fmt(d[k].mean_deg)} / ${fmt(d[k].max_deg)}`;
      lines.push(`| ${m} | ${g === 'uniform' ? 'source proportions (uniform scale)' : 'other targets'} | ${cell('left_arm')} | ${cell('right_arm')} | ${cell('left_leg')} | ${cell('right_leg')} |`);
    }
  }
  const table = (key: 'target' | 'file', title: string) => {
    const by = summariseBy(report.clips, key, methods);
    lines.push('', `| ${title} | ${methods.map((m) => `${m} MSE_h short / long`).join(' | ')} | ${methods.map((m) => `${m} skate`).join(' | ')} |`);
    lines.push(`|---|${methods.map(() => '---|').join('')}${methods.map(() => '---|').join('')}`);
    for (const [k, v] of Object.entries(by)) {
      lines.push(`| ${k} | ${methods.map((m) => (v[m] ? `${fmt(v[m].mse_h_short)} / ${fmt(v[m].mse_h_long)}` : '-')).join(' | ')} | ${methods.map((m) => fmt(v[m]?.foot_skate_cm_s)).join(' | ')} |`);
    }
  };
  table('target', 'target');
  const byTarget = summariseBy(report.clips, 'target', methods);
  lines.push('', `| target | ${methods.map((m) => `${m} self-penetration cm mean / max`).join(' | ')} | ${methods.map((m) => `${m} hand-contact err`).join(' | ')} |`);
  lines.push(`|---|${methods.map(() => '---|').join('')}${methods.map(() => '---|').join('')}`);
  for (const [k, v] of Object.entries(byTarget)) {
    lines.push(`| ${k} | ${methods.map((m) => (v[m] ? `${fmt(v[m].self_penetration_cm)} / ${fmt(v[m].self_penetration_max_cm)}` : '-')).join(' | ')} | ${methods.map((m) => fmt(v[m]?.hand_contact_err)).join(' | ')} |`);
  }
  table('file', 'clip');
  const uni = report.clips.filter((r) => r.kind === 'uniform');
  if (uni.length) {
    lines.push('', `| uniform scale s | ${methods.map((m) => `${m} RMS / H`).join(' | ')} |`, `|---|${methods.map(() => '---|').join('')}`);
    for (const s of [...new Set(uni.map((r) => r.scale))]) {
      lines.push(`| ${s} | ${methods.map((m) => fmt(meanOf(uni.filter((r) => r.scale === s && r.method === m).map((r) => r.uniform_scale_err)))).join(' | ')} |`);
    }
  }
  if (report.skipped.length) {
    lines.push('', 'skipped:');
    for (const s of report.skipped) lines.push(`- ${s.file}${s.target ? ` -> ${s.target}` : ''}${s.method ? ` (${s.method})` : ''}: ${s.reason}`);
  }
  lines.push('', 'MSE_h in cm against the copy reference (copy = 0 by definition; pose = every frame\'s root moved onto the copy\'s, so root drift is left out); foot skate in cm/s over the source\'s contact frames (the source\'s own skate in brackets); uniform-scale and cycle errors are RMS / H; smoothness 1 = as smooth as the source; self-penetration: the deepest capsule overlap per frame (cm; the source\'s own in brackets); hand-contact err: |gap / hip height| error (capsule surface gaps, hip heights) over the source\'s hand contacts; limb bone directions: the angle to the source\'s global bone directions (side bias; the copy gives 0).');
  return lines.join('\n');
}
