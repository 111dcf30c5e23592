/**
 * The page's entry: the inference worker starts loading the model (app/early.ts), then the page's code
 * (main.ts) loads, so the two download and start in parallel.
 */
import './app/early.js';

import('./main.js').catch((e: unknown) => {
  console.error(e);
  document.body.dataset.state = 'error';
});
