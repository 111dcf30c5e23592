/**
 * The page's layout from 1024 px wide up (no WebGPU flag: WebGL2 renderer, WASM inference; the layout is the
 * same with WebGPU): at 1024, 1280, 1440 and 1920 px the header's controls neither overlap each other nor
 * leave the viewport nor are cut by a parent that clips, the 3D view and the sidebar sit side by side inside
 * the window, the sidebar's panels fit its width, and the transport bar's and the view's overlays do not
 * overlap. A screenshot of each width goes to test-results/layout-<width>.png (not committed).
 */
import path from 'node:path';
import { existsSync, mkdirSync } from 'node:fs';
import type { Browser } from 'playwright-core';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import {
  ROOT, RESULTS, bannerText, chromiumMissing, launch, openPage, settledState, startDevServer, type PageRecord, type Server,
} from './harness.js';

const TRAINED = existsSync(path.join(ROOT, 'public/models/default/model.json'));
const FIXTURE = path.join(ROOT, 'tests/fixtures/tiny-model');
const WIDTHS = [1024, 1280, 1440, 1920];
const HEIGHT = 800;

/** What the page measures: boxes of named elements, and the problems found. */
interface Findings { problems: string[]; header: { name: string; x: number; y: number; w: number; h: number }[] }

let server: Server;
let browser: Browser;
let rec: PageRecord;
beforeAll(async () => {
  if (chromiumMissing) return;
  server = await startDevServer();
  browser = await launch(false);
  rec = await openPage(browser, server.origin, TRAINED ? {} : { '/e2e-model/': FIXTURE });
  await rec.page.goto(`${server.origin}/?window=64${TRAINED ? '' : '&model=e2e-model/'}`);
  const s = await settledState(rec.page, 240_000);
  expect(s, await bannerText(rec.page)).toBe('ready');
}, 300_000);
afterAll(async () => { await browser?.close(); await server?.stop(); });

describe.skipIf(chromiumMissing)('layout', () => {
  it.each(WIDTHS)('at %i px nothing in the header overlaps or is cut, and the panels fit', async (width) => {
    await rec.page.setViewportSize({ width, height: HEIGHT });
    await rec.page.waitForTimeout(400);
    mkdirSync(RESULTS, { recursive: true });
    await rec.page.screenshot({ path: path.join(RESULTS, `layout-${width}.png`), timeout: 120_000 });
    const found: Findings = await rec.page.evaluate(() => {
      const problems: string[] = [];
      const vw = document.documentElement.clientWidth, vh = document.documentElement.clientHeight;
      /** An element's box, grown to its content's (text that overflows a box it does not clip still shows, over its neighbours). */
      const box = (el: Element) => {
        const r = el.getBoundingClientRect();
        if (getComputedStyle(el).overflow !== 'visible') return r;
        const range = document.createRange();
        range.selectNodeContents(el);
        const c = range.getBoundingClientRect();
        if (c.width === 0 || c.height === 0) return r;
        const left = Math.min(r.left, c.left), top = Math.min(r.top, c.top);
        return new DOMRect(left, top, Math.max(r.right, c.right) - left, Math.max(r.bottom, c.bottom) - top);
      };
      const shown = (el: Element) => { const r = box(el); return r.width > 0 && r.height > 0 && getComputedStyle(el).visibility !== 'hidden'; };
      const overlap = (a: DOMRect, b: DOMRect) => Math.min(a.right, b.right) - Math.max(a.left, b.left) > 0.5 && Math.min(a.bottom, b.bottom) - Math.max(a.top, b.top) > 0.5;
      const inside = (a: DOMRect, b: DOMRect, slack = 0.5) => a.left >= b.left - slack && a.right <= b.right + slack && a.top >= b.top - slack && a.bottom <= b.bottom + slack;
      const name = (el: Element) => el.id ? `#${el.id}` : el.textContent?.trim() ? `"${el.textContent.trim().slice(0, 20)}"` : el.className || el.tagName;

      // The header's controls: each one the user sees or clicks.
      const controls = [
        '.brand .title', '.brand .subtitle', 'label:has(#method-tdcn) span', 'label:has(#method-copy) span',
        'label:has(#clean-feet)', 'label:has(#show-both)', '#backend-badge', '#infer-time', '#infer-progress',
        '#export-bvh', '#export-gltf', '#export-vrma',
      ].flatMap((sel) => [...document.querySelectorAll(`header.topbar ${sel}`)]).filter(shown);
      const header = controls.map((el) => { const r = box(el); return { name: name(el), x: r.x, y: r.y, w: r.width, h: r.height }; });
      for (const want of ['label:has(#method-tdcn) span', 'label:has(#method-copy) span', '#export-bvh', '#export-gltf', '#export-vrma', 'label:has(#clean-feet)', 'label:has(#show-both)']) {
        const el = document.querySelector(`header.topbar ${want}`);
        if (!el || !shown(el)) problems.push(`${want} is not shown`);
      }
      const view = new DOMRect(0, 0, vw, vh);
      controls.forEach((el, i) => {
        const r = box(el);
        if (!inside(r, view)) problems.push(`${name(el)} leaves the viewport: ${JSON.stringify(r)}`);
        // Cut by a parent that clips (overflow other than visible)?
        for (let p = el.parentElement; p && p !== document.body; p = p.parentElement) {
          if (getComputedStyle(p).overflow !== 'visible' && !inside(r, box(p))) problems.push(`${name(el)} is cut by ${name(p)}`);
        }
        // Its own text cut (wider than its box)?
        if ((el as HTMLElement).scrollWidth > (el as HTMLElement).clientWidth + 1 && getComputedStyle(el).overflow !== 'visible') problems.push(`${name(el)}'s text is cut`);
        for (const other of controls.slice(i + 1)) if (!el.contains(other) && !other.contains(el) && overlap(r, box(other))) problems.push(`${name(el)} overlaps ${name(other)}`);
      });

      // The panels: the view and the sidebar side by side below the header, inside the window.
      const headerBox = box(document.querySelector('header.topbar')!);
      const viewport = box(document.querySelector('.viewport')!), sidebar = box(document.querySelector('.sidebar')!);
      if (!inside(viewport, view) || !inside(sidebar, view)) problems.push(`view ${JSON.stringify(viewport)} or sidebar ${JSON.stringify(sidebar)} leaves the window`);
      if (viewport.right > sidebar.left + 0.5) problems.push('the view runs under the sidebar');
      if (viewport.top < headerBox.bottom - 0.5 || sidebar.top < headerBox.bottom - 0.5) problems.push('the header covers the panels');
      if (viewport.width < 480) problems.push(`the view is only ${viewport.width} px wide`);
      const side = document.querySelector<HTMLElement>('.sidebar')!;
      if (side.scrollWidth > side.clientWidth + 1) problems.push(`the sidebar's content is ${side.scrollWidth} px wide in ${side.clientWidth}`);
      for (const panel of document.querySelectorAll('.sidebar > .panel, .sidebar > footer')) {
        const r = box(panel);
        if (r.left < sidebar.left - 0.5 || r.right > sidebar.right + 0.5) problems.push(`${name(panel)} is wider than the sidebar`);
        for (const el of panel.querySelectorAll('select, button, .button, input[type="range"], output')) {
          if (shown(el) && (box(el).right > sidebar.right + 0.5 || box(el).left < sidebar.left - 0.5)) problems.push(`${name(el)} sticks out of the sidebar`);
        }
      }
      // The transport bar: every control inside it, none overlapping.
      const transport = document.querySelector('.transport')!;
      const bar = [...transport.children].filter(shown);
      bar.forEach((el, i) => {
        if (!inside(box(el), box(transport))) problems.push(`${name(el)} leaves the transport bar`);
        for (const other of bar.slice(i + 1)) if (overlap(box(el), box(other))) problems.push(`${name(el)} overlaps ${name(other)}`);
      });
      // Overlays on the view: legend, view tools and the top view apart, inside the view, above the transport bar.
      const overlays = ['.legend', '.view-tools', '.topview'].map((s) => document.querySelector(s)!).filter(shown);
      overlays.forEach((el, i) => {
        if (!inside(box(el), viewport)) problems.push(`${name(el)} leaves the view`);
        if (overlap(box(el), box(transport))) problems.push(`${name(el)} covers the transport bar`);
        for (const other of overlays.slice(i + 1)) if (overlap(box(el), box(other))) problems.push(`${name(el)} overlaps ${name(other)}`);
      });
      return { problems, header };
    });
    console.log(`${width} px: header ${found.header.map((c) => `${c.name}@${Math.round(c.x)},${Math.round(c.y)}+${Math.round(c.w)}`).join(' ')}`);
    expect(found.problems).toEqual([]);
    expect(rec.errors).toEqual([]);
  }, 180_000);
});
