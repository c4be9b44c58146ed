// The playground page (server/http/playground/index.html) in a real browser:
// Debian's headless Chromium driven by puppeteer-core (which downloads no
// browser) against a running mugl-server's HTTP address.
//
//   node playground_test.mjs --url http://127.0.0.1:PORT/ --downloads DIR
//        [--chromium /usr/bin/chromium]
//
// Run by playground_test.sh, which starts the server. Proves, in order:
//   1. the page loads, lists the model's actions and logs no console error;
//   2. typing "hugg" in the action box offers "hugging", and choosing it
//      fills the box;
//   3. count 3 + Generate: three motions stream into the list, each with its
//      index, and the selected one's seed, index, length and model version
//      are shown;
//   4. the canvas shows two skeletons: pixels of person 1's and person 2's
//      colours (client/export/html_template.h) both above a threshold;
//   5. the json download button of motion 1 saves a file (Chromium's
//      download folder, set over CDP) that parses as a mugl.motion.v1
//      document of that motion, its joints float for float those of the
//      streamed motion; the bvh and "glTF (.glb)" buttons, which need
//      rotations the generate request did not ask for, save a zip of the
//      two BVH files and a GLB; "SMPL-X (.npz)" with "y up" picked asks for
//      ?format=smplx&up=y with rotations and saves a zip of two .npz files
//      (reported and passed over while the server has no SMPL-X export);
//   6. the model and version picker (the server serves model "mugl" at
//      versions 1 and 2, labels stable -> 1 and canary -> 2, and model
//      "mugl-copy"; playground_test.sh): it offers each model and each
//      model's default, labels and versions; motions generated with a
//      version, a label or the other model come from what was picked, and a
//      download asks for the version that made its motion;
//   7. bad requests (count 0; an action name typed by hand that the model
//      does not have) show the server's message in #error, and nothing is
//      listed;
//   8. the timeline editor: three segments added (one more added, moved up
//      and down and removed again), seconds 3, own length, 2; Generate
//      timeline (seed 7, upsampled) shows the timeline in the view: the
//      frame counter has the timeline's total frames (that of a direct
//      POST v1/timelines:generate of the same request), the segmented bar
//      one block per segment named after its class, with the frames the
//      answer gives (3 s and 2 s within one frame at 30 fps), and the title
//      names the current frame's segment as the slider moves; the glb
//      download saves timeline_seed7.glb (asked with rotations); a bad
//      duration shows the server's message naming the segment. With
//      --screenshot FILE the page is saved there (docs/images/
//      playground_timeline.png).
// Prints "ok: ..." per step and "N passed, 0 failed"; exits 1 on the first
// failure. Every wait is bounded; the whole run is limited to 120 s.
import fs from 'node:fs';
import path from 'node:path';
import process from 'node:process';
import puppeteer from 'puppeteer-core';

function argument(name, fallback) {
  const i = process.argv.indexOf(`--${name}`);
  if (i >= 0 && i + 1 < process.argv.length) return process.argv[i + 1];
  if (fallback !== undefined) return fallback;
  console.error(`playground_test: --${name} is required`);
  process.exit(2);
}
const url = argument('url');
const downloads = argument('downloads');
const chromium = argument('chromium', '/usr/bin/chromium');
const screenshot = argument('screenshot', '');

const STEP_TIMEOUT_MS = 30000;
const GENERATE_TIMEOUT_MS = 60000;
const WHOLE_RUN_MS = 120000;
// The person colours, as the page and the HTML export draw them.
const PERSON_RGB = [[0xe4, 0x57, 0x2e], [0x2e, 0x86, 0xde]];
// Fewest pixels of a person's colour that count as a drawn skeleton: 23
// bones 4 px wide and 24 joint dots make thousands at 1280x800; the grid and
// the background have none of either colour.
const MIN_PERSON_PIXELS = 400;

let passed = 0;
function ok(what) {
  ++passed;
  console.log(`playground_test: ok: ${what}`);
}
class TestFailure extends Error {}
function check(condition, what) {
  if (!condition) throw new TestFailure(what);
}

let browser = null;
const watchdog = setTimeout(() => {
  console.error(`playground_test: FAILED: the run took over ${WHOLE_RUN_MS} ms`);
  if (browser && browser.process()) browser.process().kill('SIGKILL');
  process.exit(1);
}, WHOLE_RUN_MS);

// Waits for `predicate` (a function run in the page) to hold; on a timeout
// fails with `what` and the page's #status and #error.
async function waitInPage(page, predicate, what, timeout = STEP_TIMEOUT_MS,
                          ...args) {
  try {
    await page.waitForFunction(predicate, { timeout, polling: 100 }, ...args);
  } catch (e) {
    const state = await page.evaluate(() => ({
      status: document.getElementById('status').textContent,
      error: document.getElementById('error').textContent,
      listed: document.querySelectorAll('#motions li').length,
    })).catch(() => ({}));
    throw new TestFailure(`${what} (${e.message}; page: ${JSON.stringify(state)})`);
  }
}

async function setValue(page, selector, value) {
  await page.$eval(selector, (el, v) => {
    el.value = v;
    el.dispatchEvent(new Event('input', { bubbles: true }));
  }, value);
}

// Clicks Generate and waits until the page is idle again (the button is
// re-enabled once the stream or the error response has been read).
async function generate(page) {
  await page.click('#generate');
  await waitInPage(page, () => !document.getElementById('generate').disabled,
                   'generation did not finish', GENERATE_TIMEOUT_MS);
}

// Pixels of each person's colour (within a small tolerance for blending)
// on the canvas as drawn now.
function countPersonPixels(page) {
  return page.evaluate((colours) => {
    const canvas = document.getElementById('view');
    const data = canvas.getContext('2d')
        .getImageData(0, 0, canvas.width, canvas.height).data;
    const counts = colours.map(() => 0);
    for (let i = 0; i < data.length; i += 4) {
      colours.forEach((c, k) => {
        if (Math.abs(data[i] - c[0]) <= 6 && Math.abs(data[i + 1] - c[1]) <= 6 &&
            Math.abs(data[i + 2] - c[2]) <= 6) {
          ++counts[k];
        }
      });
    }
    return { counts, width: canvas.width, height: canvas.height };
  }, PERSON_RGB);
}

// The first file in `dir` that is complete (not Chromium's .crdownload),
// polled for up to `timeout` ms; fails at once if the page shows an error
// instead (e.g. the export request failed).
async function waitForDownload(page, dir, timeout) {
  const deadline = Date.now() + timeout;
  while (Date.now() < deadline) {
    const done = fs.readdirSync(dir).filter((f) => !f.endsWith('.crdownload'));
    if (done.length > 0) return path.join(dir, done[0]);
    const error = await page.$eval('#error', (e) => e.textContent);
    if (error) throw new TestFailure(`the download failed: ${error}`);
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new TestFailure(`no download arrived in ${dir} within ${timeout} ms`);
}

async function run() {
  browser = await puppeteer.launch({
    executablePath: chromium,
    headless: true,  // Chromium's new headless mode (--headless=new)
    args: ['--headless=new', '--no-sandbox', '--disable-gpu',
           '--no-first-run', '--no-default-browser-check'],
    protocolTimeout: STEP_TIMEOUT_MS,
    timeout: STEP_TIMEOUT_MS,
  });
  const page = await browser.newPage();
  page.setDefaultTimeout(STEP_TIMEOUT_MS);
  await page.setViewport({ width: 1280, height: 800, deviceScaleFactor: 1 });
  const consoleErrors = [];
  const pageErrors = [];
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => pageErrors.push(String(e)));

  // 1. The page loads and lists the actions.
  const response = await page.goto(url, { waitUntil: 'load' });
  check(response && response.status() === 200,
        `GET ${url} answered ${response && response.status()}`);
  check((response.headers()['content-type'] || '').startsWith('text/html'),
        `GET / is ${response.headers()['content-type']}, not text/html`);
  await waitInPage(page, () => document.body.dataset.ready === 'true' ||
                               document.getElementById('error').textContent,
                   'the page did not load the model');
  const loadError = await page.$eval('#error', (e) => e.textContent);
  check(loadError === '', `the page shows an error on load: ${loadError}`);
  const viewpoints = await page.$$eval('#viewpoint option', (o) => o.length);
  check(viewpoints >= 1, 'no viewpoint offered');
  check(consoleErrors.length === 0 && pageErrors.length === 0,
        `console errors on load: ${JSON.stringify(consoleErrors.concat(pageErrors))}`);
  ok(`the page loads with no console error (${viewpoints} viewpoints)`);

  // 2. Typing "hugg" offers "hugging"; choosing it fills the box.
  await page.click('#class');
  await page.type('#class', 'hugg');
  await page.waitForSelector('#class-options li[data-name="hugging"]');
  const offered = await page.$$eval('#class-options li', (l) => l.map((e) => e.dataset.name));
  check(offered.every((n) => n.includes('hugg')),
        `"hugg" offers actions without "hugg": ${offered}`);
  await page.click('#class-options li[data-name="hugging"]');
  const chosen = await page.$eval('#class', (e) => e.value);
  check(chosen === 'hugging', `the action box holds "${chosen}", not "hugging"`);
  ok(`typing "hugg" offers ${JSON.stringify(offered)}; "hugging" chosen`);

  // 3. Count 3, Generate: three motions stream into the list.
  await setValue(page, '#count', '3');
  await setValue(page, '#seed', '42');
  // The list's sizes as items arrive, for the log (a batch of three may reach
  // the page in one read, so 1, 2, 3 is not required).
  await page.evaluate(() => {
    window.__listSizes = [];
    new MutationObserver(() => {
      window.__listSizes.push(document.querySelectorAll('#motions li').length);
    }).observe(document.getElementById('motions'), { childList: true });
  });
  await generate(page);
  const listed = await page.$$eval('#motions li', (l) => l.map((e) => ({
    index: e.dataset.index, text: e.firstChild.textContent,
    formats: Array.from(e.querySelectorAll('button.download')).map((b) => b.dataset.format),
    labels: Array.from(e.querySelectorAll('button.download')).map((b) => b.textContent),
  })));
  const errorAfterGenerate = await page.$eval('#error', (e) => e.textContent);
  check(errorAfterGenerate === '', `Generate showed an error: ${errorAfterGenerate}`);
  check(listed.length === 3, `${listed.length} motions listed, not 3`);
  listed.forEach((m, i) => {
    check(m.index === String(i), `list item ${i} is motion ${m.index}`);
    check(m.text.includes('hugging'), `list item ${i} reads "${m.text}"`);
    check(['json', 'npz', 'bvh', 'html', 'smplx', 'glb'].every((f) => m.formats.includes(f)),
          `list item ${i} offers ${m.formats}`);
    check(m.labels.includes('SMPL-X (.npz)') && m.labels.includes('glTF (.glb)'),
          `list item ${i} reads ${m.labels}`);
  });
  const upOptions = await page.$$eval('#smplx-up option', (o) => o.map((e) => e.value));
  const upChosen = await page.$eval('#smplx-up', (e) => e.value);
  check(JSON.stringify(upOptions) === JSON.stringify(['z', 'y']) && upChosen === 'z',
        `the SMPL-X up axis offers ${JSON.stringify(upOptions)}, "${upChosen}" chosen`);
  const sizes = await page.evaluate(() => window.__listSizes.filter((n) => n > 0));
  const details = await page.$eval('#details', (e) => e.textContent);
  check(/seed 42\b/.test(details) && /motion 0\b/.test(details) &&
        /\d+ frames, \d+\.\d\d s/.test(details) && /mugl-/.test(details),
        `the details read "${details}"`);
  ok(`three motions streamed in (list sizes seen ${JSON.stringify(sizes)}:` +
     ` ${listed.map((m) => m.text).join(' | ')}); details "${details}"`);

  // 4. Two skeletons on the canvas: pause, then count each colour.
  const playLabel = await page.$eval('#play', (e) => e.textContent);
  if (playLabel === 'Pause') await page.click('#play');
  const pixels = await countPersonPixels(page);
  check(pixels.counts[0] > MIN_PERSON_PIXELS && pixels.counts[1] > MIN_PERSON_PIXELS,
        `person pixels ${JSON.stringify(pixels.counts)} on ${pixels.width}x${pixels.height}` +
        ` (each must exceed ${MIN_PERSON_PIXELS})`);
  // Scrubbing to the last frame redraws (the counter follows the slider).
  const last = await page.$eval('#slider', (e) => e.max);
  await setValue(page, '#slider', last);
  const counter = await page.$eval('#counter', (e) => e.textContent);
  check(counter === `frame ${Number(last) + 1} / ${Number(last) + 1}`,
        `after scrubbing to ${last} the counter reads "${counter}"`);
  ok(`two skeletons drawn: ${pixels.counts[0]} and ${pixels.counts[1]} pixels` +
     ` of the two colours on ${pixels.width}x${pixels.height}; scrubbed to "${counter}"`);

  // 5. The json download of motion 1 arrives and parses.
  fs.mkdirSync(downloads, { recursive: true });
  const cdp = await browser.target().createCDPSession();
  await cdp.send('Browser.setDownloadBehavior',
                 { behavior: 'allow', downloadPath: downloads });
  await page.click('#motions li:nth-child(2) button.download[data-format="json"]');
  const file = await waitForDownload(page, downloads, STEP_TIMEOUT_MS);
  const downloadError = await page.$eval('#error', (e) => e.textContent);
  check(downloadError === '', `the download showed an error: ${downloadError}`);
  check(file.endsWith('.json'), `the download is ${path.basename(file)}`);
  const doc = JSON.parse(fs.readFileSync(file, 'utf8'));
  check(doc.schema === 'mugl.motion.v1', `the download's schema is ${doc.schema}`);
  check(doc.class_name === 'hugging' && Number(doc.index) === 1 &&
        String(doc.seed) === '42' && doc.num_people === 2,
        `the download is ${doc.class_name} motion ${doc.index} seed ${doc.seed}` +
        ` with ${doc.num_people} people`);
  check(listed[1].text.includes(`${doc.num_frames} frames`),
        `the download has ${doc.num_frames} frames; the list says "${listed[1].text}"`);
  check(Array.isArray(doc.joints) && doc.joints.length === doc.num_frames,
        `the download's joints hold ${doc.joints && doc.joints.length} frames`);
  // The file holds the motion the stream carried, float for float (the same
  // request generates the same motions; both are y-up here).
  const streamed = await page.evaluate(async () => {
    const response = await fetch('v1/motions:generate', {
      method: 'POST', headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify({ className: 'hugging', count: 3, seed: '42',
                             viewpoint: 0, frame: 'COORDINATE_FRAME_Y_UP_CENTERED',
                             upsample: false }),
    });
    const lines = (await response.text()).split('\n').filter((l) => l.trim());
    return JSON.parse(lines[1]);
  });
  const flat = doc.joints.flat(3);
  check(flat.length === streamed.joints.length,
        `the download has ${flat.length} joint values, the stream ${streamed.joints.length}`);
  const differing = flat.filter((v, i) => Math.fround(v) !== Math.fround(streamed.joints[i]));
  check(differing.length === 0,
        `${differing.length} of ${flat.length} joint values differ from the streamed motion`);
  ok(`downloaded ${path.basename(file)}: ${doc.class_name} motion ${doc.index},` +
     ` ${doc.num_frames} frames, ${doc.num_people} people, joints equal to the` +
     ` streamed motion's`);
  check(pageErrors.length === 0, `page errors: ${pageErrors}`);

  // 5b. The downloads that need rotations: bvh, glb and SMPL-X (y up).
  await page.select('#smplx-up', 'y');
  const exportUrls = [];
  const onExport = (r) => {
    if (r.url().includes('v1/motions:export')) {
      exportUrls.push({ url: r.url(), body: JSON.parse(r.postData()) });
    }
  };
  page.on('request', onExport);
  const saved = [];
  for (const [format, want] of [['bvh', /^hugging_seed42_0001\.zip$/],
                                ['glb', /^hugging_seed42_0001\.glb$/],
                                ['smplx', /^hugging_seed42_0001\.zip$/]]) {
    const dir = path.join(downloads, format);
    fs.mkdirSync(dir, { recursive: true });
    await cdp.send('Browser.setDownloadBehavior', { behavior: 'allow', downloadPath: dir });
    await page.click(`#motions li:nth-child(2) button.download[data-format="${format}"]`);
    let got;
    try {
      got = await waitForDownload(page, dir, STEP_TIMEOUT_MS);
    } catch (e) {
      const shown = await page.$eval('#error', (el) => el.textContent);
      if (format === 'smplx' && /HTTP 400 INVALID_ARGUMENT: format:/.test(shown)) {
        saved.push(`smplx not offered by this server ("${shown}")`);
        continue;
      }
      throw e;
    }
    const bytes = fs.readFileSync(got);
    const magic = bytes.subarray(0, 4).toString('latin1');
    check(want.test(path.basename(got)), `the ${format} download is ${path.basename(got)}`);
    check(magic === (format === 'glb' ? 'glTF' : 'PK\x03\x04'),
          `the ${format} download starts with ${JSON.stringify(magic)}`);
    if (format !== 'glb') {
      const text = bytes.toString('latin1');
      const ext = format === 'bvh' ? 'bvh' : 'npz';
      check(text.includes(`hugging_seed42_0001_p1.${ext}`) &&
            text.includes(`hugging_seed42_0001_p2.${ext}`),
            `the ${format} zip does not name both people's files`);
    }
    saved.push(`${format}: ${path.basename(got)} (${bytes.length} bytes)`);
  }
  page.off('request', onExport);
  check(exportUrls.length === 3, `${exportUrls.length} export requests seen, not 3`);
  check(exportUrls.every((e) => e.body.includeRotations === true),
        'an export that needs rotations was asked without includeRotations');
  const smplxUrl = exportUrls[2].url;
  check(/[?&]format=smplx(&|$)/.test(smplxUrl) && /[?&]up=y(&|$)/.test(smplxUrl) &&
        /[?&]index=1(&|$)/.test(smplxUrl), `the SMPL-X download asked for ${smplxUrl}`);
  await page.select('#smplx-up', 'z');
  ok(`downloads with rotations: ${saved.join('; ')}; SMPL-X asked for ` +
     `${smplxUrl.slice(smplxUrl.indexOf('v1/'))}`);

  // 6. The model and version picker.
  const modelOptions = await page.$$eval('#model option', (o) => o.map((e) => e.value));
  const chosenModel = await page.$eval('#model', (e) => e.value);
  check(JSON.stringify(modelOptions) === JSON.stringify(['mugl', 'mugl-copy']) &&
        chosenModel === 'mugl',
        `the model picker offers ${JSON.stringify(modelOptions)}, "${chosenModel}" chosen`);
  const versionOptions = await page.$$eval('#version option', (o) => o.map((e) => e.value));
  check(JSON.stringify(versionOptions) === JSON.stringify(['', 'canary', 'stable', '1', '2']),
        `the version picker offers ${JSON.stringify(versionOptions)}`);
  // Picks `model` and `version` (a select's value), waits for the page to
  // load that version's actions, generates one hugging motion and returns
  // the details line.
  async function generateWith(model, version) {
    await page.select('#model', model);
    await page.select('#version', version);
    await waitInPage(page, () => document.body.dataset.ready === 'true',
                     `the page did not load ${model} ${version}`);
    await setValue(page, '#class', 'hugging');
    await setValue(page, '#count', '1');
    await generate(page);
    const error = await page.$eval('#error', (e) => e.textContent);
    check(error === '', `generating with ${model} "${version}" showed ${error}`);
    check(await page.$$eval('#motions li', (l) => l.length) === 1,
          `generating with ${model} "${version}" listed no motion`);
    return page.$eval('#details', (e) => e.textContent);
  }
  const picked = [];
  for (const [model, version, want] of [['mugl', '2', 'mugl v2'],
                                        ['mugl', 'stable', 'mugl v1'],
                                        ['mugl', 'canary', 'mugl v2'],
                                        ['mugl-copy', '', 'mugl-copy v1']]) {
    const text = await generateWith(model, version);
    check(text.includes(` ${want} `), `${model} "${version}": the details read "${text}"`);
    picked.push(`${model} "${version}" -> ${want}`);
  }
  // The picker is reset for the other model: only its default and version 1.
  const copyVersions = await page.$$eval('#version option', (o) => o.map((e) => e.value));
  check(JSON.stringify(copyVersions) === JSON.stringify(['', '1']),
        `mugl-copy's versions are ${JSON.stringify(copyVersions)}`);
  // A motion made through the "canary" label is downloaded from version 2
  // itself (the request the page sends names it).
  await generateWith('mugl', 'canary');
  const exportBodies = [];
  const onRequest = (r) => {
    if (r.url().includes('v1/motions:export')) exportBodies.push(r.postData());
  };
  page.on('request', onRequest);
  const pinnedDownloads = path.join(downloads, 'pinned');
  fs.mkdirSync(pinnedDownloads, { recursive: true });
  await cdp.send('Browser.setDownloadBehavior',
                 { behavior: 'allow', downloadPath: pinnedDownloads });
  await page.click('#motions li:nth-child(1) button.download[data-format="json"]');
  const pinnedFile = await waitForDownload(page, pinnedDownloads, STEP_TIMEOUT_MS);
  page.off('request', onRequest);
  check(exportBodies.length === 1, `${exportBodies.length} export requests seen`);
  const exportRequest = JSON.parse(exportBodies[0]);
  check(exportRequest.model === 'mugl' && exportRequest.modelVersion === '2',
        `the download asked for ${exportRequest.model} "${exportRequest.modelVersion}"`);
  ok(`the picker offers ${JSON.stringify(modelOptions)} and ` +
     `${JSON.stringify(versionOptions)}; ${picked.join(', ')}; the canary ` +
     `motion's download (${path.basename(pinnedFile)}) asked for version 2`);
  await page.select('#model', 'mugl');
  await page.select('#version', '');
  await waitInPage(page, () => document.body.dataset.ready === 'true',
                   'the page did not load the default model again');

  // 7. Bad requests show the server's message. (Chromium logs each failed
  // response in the console; that is expected from here on.)
  await setValue(page, '#count', '0');
  await generate(page);
  const countError = await page.$eval('#error', (e) => e.textContent);
  check(countError.includes('HTTP 400') && countError.includes('INVALID_ARGUMENT') &&
        countError.includes('count: 0 is out of range [1, 256]'),
        `count 0 shows "${countError}"`);
  check(await page.$$eval('#motions li', (l) => l.length) === 0,
        'motions are still listed after a failed request');
  ok(`count 0 shows "${countError}"`);

  const unknown = 'waltzing on the ceiling';
  await setValue(page, '#class', unknown);
  await setValue(page, '#count', '3');
  await generate(page);
  const classError = await page.$eval('#error', (e) => e.textContent);
  check(/HTTP 40[04] (INVALID_ARGUMENT|NOT_FOUND): \S/.test(classError) &&
        classError.includes(unknown),
        `the unknown action "${unknown}" shows "${classError}"`);
  ok(`an unknown action shows "${classError}"`);
  check(pageErrors.length === 0, `page errors: ${pageErrors}`);

  await timelineEditor(page, cdp);
  check(pageErrors.length === 0, `page errors: ${pageErrors}`);
}

// 8. The timeline editor (see the top of the file).
async function timelineEditor(page, cdp) {
  const segments = () => page.$$eval('#tl-segments li', (l) => l.map((li) => ({
    name: li.querySelector('.tl-class').value,
    seconds: li.querySelector('.tl-seconds').value,
    up: li.querySelector('.tl-up').disabled,
    down: li.querySelector('.tl-down').disabled,
  })));
  check((await segments()).length === 0, 'the editor starts with segments');
  check(await page.$eval('#tl-generate', (b) => b.disabled),
        'Generate timeline is enabled with no segment');
  // Fills segment `n` (1-based).
  async function fill(n, name, seconds) {
    const li = `#tl-segments li:nth-child(${n})`;
    await page.select(`${li} .tl-class`, name);
    await setValue(page, `${li} .tl-seconds`, seconds);
  }
  const plan = [['walking towards', '3'], ['shaking hands', ''], ['hugging', '2']];
  for (let i = 0; i < plan.length; ++i) {
    await page.click('#tl-add');
    await fill(i + 1, ...plan[i]);
  }
  // A fourth one: moved up, down, then removed.
  await page.click('#tl-add');
  await fill(4, 'clapping', '1');
  await page.click('#tl-segments li:nth-child(4) .tl-up');
  let names = (await segments()).map((s) => s.name);
  check(JSON.stringify(names) === JSON.stringify(
      ['walking towards', 'shaking hands', 'clapping', 'hugging']),
        `after moving segment 4 up the segments are ${JSON.stringify(names)}`);
  await page.click('#tl-segments li:nth-child(3) .tl-down');
  await page.click('#tl-segments li:nth-child(4) .tl-remove');
  const listed = await segments();
  check(JSON.stringify(listed.map((s) => [s.name, s.seconds])) === JSON.stringify(plan),
        `the editor holds ${JSON.stringify(listed)}`);
  check(listed[0].up && !listed[0].down && !listed[2].up && listed[2].down,
        `the move buttons' states are ${JSON.stringify(listed)}`);
  ok(`the editor holds ${JSON.stringify(plan)} (a fourth segment moved up, ` +
     'down and removed)');

  await setValue(page, '#seed', '7');
  await page.$eval('#upsample', (e) => { e.checked = true; });
  await page.click('#tl-generate');
  await waitInPage(page, () => !document.getElementById('tl-generate').disabled,
                   'the timeline did not finish', GENERATE_TIMEOUT_MS);
  const error = await page.$eval('#error', (e) => e.textContent);
  check(error === '', `Generate timeline showed an error: ${error}`);
  // The same request straight to the server: the frames and ranges to expect.
  const answer = await page.evaluate(async () => {
    const response = await fetch('v1/timelines:generate', {
      method: 'POST', headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify({
        segments: [{ className: 'walking towards', seconds: 3 },
                   { className: 'shaking hands' },
                   { className: 'hugging', seconds: 2 }],
        seed: '7', viewpoint: 0, frame: 'COORDINATE_FRAME_Y_UP_CENTERED',
        upsample: true }),
    });
    const doc = await response.json();
    return { totalFrames: doc.totalFrames, numFrames: doc.motion.numFrames,
             segments: doc.segments.map((s) => ({ name: s.className,
               first: s.firstFrame || 0, frames: s.numFrames })) };
  });
  check(answer.totalFrames === answer.numFrames && answer.segments.length === 3,
        `the direct answer is ${JSON.stringify(answer)}`);
  const total = answer.totalFrames;
  const counter = await page.$eval('#counter', (e) => e.textContent);
  check(new RegExp(`^frame \\d+ / ${total}$`).test(counter),
        `the counter reads "${counter}", not "frame n / ${total}"`);
  const bar = await page.$$eval('#tl-bar .tl-seg', (b) => b.map((e) => ({
    name: e.dataset.name, text: e.textContent,
    first: Number(e.dataset.first), frames: Number(e.dataset.frames) })));
  check(await page.$eval('#tl-track', (e) => !e.hidden), 'the segment bar is hidden');
  check(JSON.stringify(bar.map((b) => b.name)) ===
        JSON.stringify(['walking towards', 'shaking hands', 'hugging']) &&
        bar.every((b) => b.text === b.name),
        `the bar's segments are ${JSON.stringify(bar)}`);
  check(JSON.stringify(bar.map((b) => ({ name: b.name, first: b.first, frames: b.frames }))) ===
        JSON.stringify(answer.segments), `the bar ${JSON.stringify(bar)} is not the answer's ` +
        `${JSON.stringify(answer.segments)}`);
  check(bar.reduce((n, b) => n + b.frames, 0) === total, 'the bar does not add up');
  check(Math.abs(bar[0].frames - 90) <= 1 && Math.abs(bar[2].frames - 60) <= 1,
        `3 s and 2 s at 30 fps are ${bar[0].frames} and ${bar[2].frames} frames`);
  const summary = await page.$eval('#tl-summary', (e) => e.textContent);
  check(summary.includes(`${total} frames`) && summary.includes('seed 7'),
        `the summary reads "${summary}"`);
  // The title follows the segment of the current frame.
  const titles = [];
  for (const b of bar) {
    await setValue(page, '#slider', String(b.first + Math.floor(b.frames / 2)));
    const title = await page.$eval('#title', (e) => e.textContent);
    const active = await page.$$eval('#tl-bar .tl-seg.active', (l) => l.map((e) => e.dataset.name));
    check(title.startsWith(b.name) && JSON.stringify(active) === JSON.stringify([b.name]),
          `at frame ${b.first + Math.floor(b.frames / 2)} the title reads "${title}", ` +
          `active ${JSON.stringify(active)}`);
    titles.push(title);
  }
  ok(`timeline of ${total} frames: counter "${counter}", bar ` +
     `${bar.map((b) => `${b.name} [${b.first}, +${b.frames})`).join(', ')}; titles ` +
     `${JSON.stringify(titles)}`);

  if (screenshot) {
    await setValue(page, '#slider', String(bar[1].first + Math.floor(bar[1].frames / 2)));
    await setValue(page, '#class', '');  // step 7's leftover
    await page.$eval('#panel', (p) => { p.scrollTop = p.scrollHeight; });
    await page.screenshot({ path: screenshot });
    ok(`screenshot saved as ${screenshot}`);
  }

  // The glb download of the timeline.
  const dir = path.join(downloads, 'timeline');
  fs.mkdirSync(dir, { recursive: true });
  await cdp.send('Browser.setDownloadBehavior', { behavior: 'allow', downloadPath: dir });
  const asked = [];
  const onRequest = (r) => {
    if (r.url().includes('v1/timelines:generate?')) {
      asked.push({ url: r.url(), body: JSON.parse(r.postData()) });
    }
  };
  page.on('request', onRequest);
  await page.click('#tl-downloads button.download[data-format="glb"]');
  const file = await waitForDownload(page, dir, STEP_TIMEOUT_MS);
  page.off('request', onRequest);
  const bytes = fs.readFileSync(file);
  check(path.basename(file) === 'timeline_seed7.glb', `the download is ${path.basename(file)}`);
  check(bytes.subarray(0, 4).toString('latin1') === 'glTF',
        'the timeline download is not a GLB');
  check(asked.length === 1 && /[?&]format=glb(&|$)/.test(asked[0].url) &&
        asked[0].body.includeRotations === true && asked[0].body.seed === '7' &&
        asked[0].body.segments.length === 3 && asked[0].body.upsample === true,
        `the download asked ${JSON.stringify(asked)}`);
  ok(`downloaded ${path.basename(file)} (${bytes.length} bytes) with ` +
     `${asked[0].url.slice(asked[0].url.indexOf('v1/'))}`);

  // A bad duration: the server's message names the segment.
  await setValue(page, '#tl-segments li:nth-child(2) .tl-seconds', '-1');
  await page.click('#tl-generate');
  await waitInPage(page, () => !document.getElementById('tl-generate').disabled &&
                               document.getElementById('error').textContent,
                   'a bad timeline showed no error');
  const badError = await page.$eval('#error', (e) => e.textContent);
  check(badError.includes('HTTP 400') && badError.includes('segments[1]'),
        `a duration of -1 s shows "${badError}"`);
  ok(`a duration of -1 s shows "${badError}"`);
  await setValue(page, '#tl-segments li:nth-child(2) .tl-seconds', '');
}

let exitCode = 0;
try {
  await run();
} catch (e) {
  exitCode = 1;
  console.error(`playground_test: FAILED: ${e instanceof TestFailure ? e.message : e.stack}`);
} finally {
  if (browser) await browser.close().catch(() => {});
  clearTimeout(watchdog);
}
console.log(`${passed} passed, ${exitCode} failed`);
process.exit(exitCode);
