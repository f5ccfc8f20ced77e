// Not a test (no timing in tests): measures Live mode's latency from audio in to pose shown, as
// the page measures it, for each look-ahead, against a real `transgesture serve`, and prints a
// Markdown table for docs/viewer.md. Same environment as the tests, plus MODEL (a model file;
// default: a small untrained one), STREAM_SECONDS (audio streamed per run, default 9) and LOOKAHEADS
// (default "0 3 6"), PARAMS (more of the page's URL parameters, e.g. "&aa=0"). Run: TG_CLI=build/transgesture TG_MAKE_MODEL=build/tests/tg_make_model
//   TG_SOURCE_DIR=$PWD TG_SPEECH_WAV=../shared/data/speech/jfk.wav node tests/browser/measure_latency.mjs
import fs from 'node:fs';
import { startServer, openBrowser, makeModel, tempDir, waitStatus, env, speechWav } from './harness.mjs';

const seconds = Number(process.env.STREAM_SECONDS || 9);
const extra = process.env.PARAMS || '';
const lookaheads = (process.env.LOOKAHEADS || '0 3 6').split(/\s+/).filter(Boolean);
const SKIP = 13; // the first frames wait for the first whole smoothing window: start-up, not steady state

const q = (v, p) => v[Math.min(v.length - 1, Math.floor(p * v.length))];
const dir = tempDir('latency');
const server = await startServer(process.env.MODEL || makeModel(dir));
const rows = [];
try {
  for (const k of lookaheads) {
    const { browser, page, problems } = await openBrowser({ audioFile: speechWav() });
    try {
      await page.goto(`${server.url}/?live=1&lookahead=${k}${extra}`, { waitUntil: 'load', timeout: 30_000 });
      await waitStatus(page, (s) => s.sampleRate > 0 && s.samplesSent >= seconds * s.sampleRate, 60_000, 'audio streamed');
      await page.evaluate(() => window.tgStopLive());
      const s = await waitStatus(page, (x) => x.state === 'done', 20_000, 'done');
      const v = s.latencies.slice(SKIP).sort((a, b) => a - b);
      rows.push({ k, algo: s.algorithmicMs, median: q(v, 0.5), p95: q(v, 0.95), arrival: s.arrivalMs, refresh: s.refreshMs,
        frames: s.framesReceived, aa: s.antialias, problems: problems.length });
    } finally {
      await browser.close();
    }
  }
} finally {
  await server.stop();
  fs.rmSync(dir, { recursive: true, force: true });
}
console.log('| look-ahead (frames) | algorithmic (ms) | audio in → pose shown, median (ms) | p95 (ms) | median − algorithmic (ms) | audio in → frame arrived, median (ms) | screen refresh (ms) | antialias | frames |');
console.log('|---|---|---|---|---|---|---|---|---|');
for (const r of rows)
  console.log(`| ${r.k} | ${r.algo.toFixed(1)} | ${r.median.toFixed(1)} | ${r.p95.toFixed(1)} | ${(r.median - r.algo).toFixed(1)} | ${r.arrival.toFixed(1)} | ${r.refresh.toFixed(1)} | ${r.aa ? 'on' : 'off'} | ${r.frames}${r.problems ? ` (${r.problems} console errors)` : ''} |`);
