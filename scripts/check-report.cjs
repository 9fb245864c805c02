// Driven by scripts/check-report.sh: node check-report.cjs CHROMIUM PAGE SHOTS CACHE
'use strict';
const fs = require('fs');
const os = require('os');
const path = require('path');

const [chromiumPath, page, shots, cache] = process.argv.slice(2);
const { chromium } = require(path.join(cache, 'node_modules', 'playwright-core'));

const WIDTHS = [1400, 600];
const HEIGHT = 900; // the first screen

async function check(context, width) {
  const tab = await context.newPage();
  await tab.setViewportSize({ width, height: HEIGHT });
  await tab.goto('file://' + path.resolve(page), { waitUntil: 'load' });
  // Measured as a reader first sees the page (figures on request closed);
  // the images are checked with every <details> open.
  const m = await tab.evaluate(async () => {
    const imgs = Array.from(document.images);
    const root = document.documentElement;
    const f = document.getElementById('findings');
    const card = f && f.querySelector('.card');
    // Elements that stick out to the right, for the message.
    const wide = [];
    for (const e of document.body.querySelectorAll('*')) {
      const r = e.getBoundingClientRect();
      if (r.right > root.clientWidth + 1 && !e.closest('.scroll')) wide.push(e.tagName.toLowerCase() + (e.id ? '#' + e.id : '') + ' ' + Math.round(r.right));
      if (wide.length >= 5) break;
    }
    window.scrollTo(0, 0);
    return {
      images: imgs.length,
      scrollWidth: root.scrollWidth,
      clientWidth: root.clientWidth,
      height: root.scrollHeight,
      findingsTop: f ? Math.round(f.getBoundingClientRect().top + window.scrollY) : null,
      firstCardTop: card ? Math.round(card.getBoundingClientRect().top + window.scrollY) : null,
      firstImgTop: imgs.length ? Math.round(imgs[0].getBoundingClientRect().top + window.scrollY) : null,
      wide,
    };
  });
  await tab.screenshot({ path: path.join(shots, `first-screen-${width}.png`) });
  await tab.screenshot({ path: path.join(shots, `full-${width}.jpg`), fullPage: true, type: 'jpeg', quality: 40 });
  const opened = await tab.evaluate(async () => {
    document.querySelectorAll('details').forEach((d) => { d.open = true; });
    const imgs = Array.from(document.images);
    await Promise.all(imgs.map((i) => (i.complete && i.naturalWidth > 0 ? null : i.decode().catch(() => null))));
    return {
      broken: imgs.filter((i) => !(i.complete && i.naturalWidth > 0)).map((i) => i.getAttribute('src')),
      scrollWidth: document.documentElement.scrollWidth,
      clientWidth: document.documentElement.clientWidth,
    };
  });
  m.broken = opened.broken;
  if (opened.scrollWidth > m.scrollWidth) m.scrollWidth = opened.scrollWidth;
  await tab.close();
  const failures = [];
  if (m.broken.length) failures.push(`${m.broken.length} broken image(s): ${m.broken.slice(0, 5).join(', ')}`);
  if (m.scrollWidth > m.clientWidth) failures.push(`scrolls sideways: ${m.scrollWidth} px of content in ${m.clientWidth} px (${m.wide.join('; ')})`);
  if (m.findingsTop === null) failures.push('no element with id="findings"');
  else if (m.firstCardTop === null || m.firstCardTop >= HEIGHT) failures.push(`the findings are not on the first screen (section at ${m.findingsTop} px, first card at ${m.firstCardTop} px, screen ${HEIGHT} px)`);
  console.log(`${width} px: page ${m.height} px tall, findings at ${m.findingsTop} px (first card at ${m.firstCardTop} px), first image at ${m.firstImgTop} px, ${m.images} images, widest content ${m.scrollWidth} px`);
  return failures.map((f) => `${width} px: ${f}`);
}

(async () => {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'spacearm-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: chromiumPath,
    headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
  let failures = [];
  try {
    for (const w of WIDTHS) failures = failures.concat(await check(context, w));
  } finally {
    await context.close();
    fs.rmSync(profile, { recursive: true, force: true });
  }
  console.log(`screenshots in ${shots}`);
  if (failures.length) {
    for (const f of failures) console.error(`check-report: ${f}`);
    process.exit(1);
  }
  console.log('check-report: ok');
})().catch((e) => { console.error(e); process.exit(1); });
