/**
 * The transport bar: play/pause, frame step, timeline scrubber, frame counter and time, speed and loop,
 * bound to a `Playback`. Keyboard: Space plays/pauses, Left/Right step one frame (Shift: 10), Home/End.
 *
 * ```ts
 * bindTransport(pb, {
 *   play: el('#play'), back: el('#step-back'), forward: el('#step-forward'),
 *   timeline: el('#timeline'), counter: el('#frame-counter'), speed: el('#speed'), loop: el('#loop'),
 * });
 * ```
 */
import type { Playback, PlaybackState } from './playback.js';

export interface TransportElements {
  play: HTMLButtonElement;
  back: HTMLButtonElement;
  forward: HTMLButtonElement;
  timeline: HTMLInputElement;
  counter: HTMLElement;
  speed: HTMLSelectElement;
  loop: HTMLInputElement;
}

const svg = (path: string): string =>
  `<svg viewBox="0 0 16 16" width="14" height="14" aria-hidden="true"><path fill="currentColor" d="${path}"/></svg>`;
/** Icons drawn as SVG (symbol fonts are not everywhere). */
export const ICONS = {
  play: svg('M4 2.5v11l9-5.5z'),
  pause: svg('M3.5 2.5h3v11h-3zM9.5 2.5h3v11h-3z'),
  back: svg('M3 2.5h2v11H3zM14 2.5v11L6 8z'),
  forward: svg('M11 2.5h2v11h-2zM2 2.5v11L10 8z'),
};

export function bindTransport(pb: Playback, el: TransportElements): () => void {
  el.back.innerHTML = ICONS.back;
  el.forward.innerHTML = ICONS.forward;
  el.play.addEventListener('click', () => pb.toggle());
  el.back.addEventListener('click', () => pb.step(-1));
  el.forward.addEventListener('click', () => pb.step(1));
  let resumeAfterScrub = false;
  el.timeline.addEventListener('pointerdown', () => { resumeAfterScrub = pb.playing; if (resumeAfterScrub) pb.pause(); });
  el.timeline.addEventListener('input', () => pb.seek(Number(el.timeline.value)));
  el.timeline.addEventListener('change', () => { if (resumeAfterScrub) { resumeAfterScrub = false; pb.play(); } });
  el.speed.addEventListener('change', () => pb.setSpeed(Number(el.speed.value)));
  el.loop.addEventListener('change', () => pb.setLoop(el.loop.checked));

  const onKey = (e: KeyboardEvent): void => {
    const t = e.target as HTMLElement | null;
    if (t && (t.tagName === 'INPUT' && (t as HTMLInputElement).type !== 'range' || t.tagName === 'SELECT' || t.tagName === 'TEXTAREA')) return;
    const n = e.shiftKey ? 10 : 1;
    if (e.code === 'Space') { pb.toggle(); e.preventDefault(); }
    else if (e.code === 'ArrowLeft') { pb.step(-n); e.preventDefault(); }
    else if (e.code === 'ArrowRight') { pb.step(n); e.preventDefault(); }
    else if (e.code === 'Home') { pb.seek(0); e.preventDefault(); }
    else if (e.code === 'End') { pb.seek(pb.frameCount - 1); e.preventDefault(); }
  };
  window.addEventListener('keydown', onKey);

  const part = (name: string) => Object.assign(document.createElement('span'), { className: `counter-${name}` });
  const counter = { frames: part('frames'), time: part('time'), fps: part('fps') };
  el.counter.replaceChildren(counter.frames, counter.time, counter.fps);
  const render = (s: PlaybackState): void => {
    if (el.play.dataset.playing !== String(s.playing)) {
      el.play.dataset.playing = String(s.playing);
      el.play.innerHTML = s.playing ? ICONS.pause : ICONS.play;
    }
    el.play.title = s.playing ? 'Pause (Space)' : 'Play (Space)';
    el.play.setAttribute('aria-label', s.playing ? 'Pause' : 'Play');
    el.timeline.max = String(s.frameCount - 1);
    if (Number(el.timeline.value) !== s.frame) el.timeline.value = String(s.frame);
    const width = String(s.frameCount).length;
    counter.frames.textContent = `${String(s.frame + 1).padStart(width, ' ')} / ${s.frameCount}`;
    counter.time.textContent = `  ·  ${s.time.toFixed(2)} / ${s.duration.toFixed(2)} s`;
    counter.fps.textContent = `  ·  ${round(s.fps)} fps`; // hidden on narrow windows (the source panel says it too)
    el.loop.checked = s.loop;
    if (Number(el.speed.value) !== s.speed) el.speed.value = String(s.speed);
  };
  const off = pb.onChange(render);
  render(pb.state());
  return () => { off(); window.removeEventListener('keydown', onKey); };
}

function round(x: number): string {
  return Math.abs(x - Math.round(x)) < 0.01 ? String(Math.round(x)) : x.toFixed(2);
}
