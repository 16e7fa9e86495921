// Plays an MP4 in Debian's Chromium (headless, driven by playwright-core over the DevTools
// protocol; no browser download) and prints what the browser saw as one JSON line: whether it
// can play H.264, the decoded size and duration, and the frames it presented and decoded while
// playing to the end. Run by tests/movie/movie_test.cc:
//   node tests/js/play_movie.mjs MOVIE.mp4
import { chromium } from 'playwright-core';
import { readFileSync } from 'node:fs';

const file = process.argv[2];
if (!file) {
  console.error('usage: node play_movie.mjs MOVIE.mp4');
  process.exit(2);
}
const browser = await chromium.launch({
  executablePath: process.env.SPARSEVIEW_BROWSER || '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
         '--disable-background-networking', '--disable-component-update', '--disable-sync',
         '--autoplay-policy=no-user-gesture-required'],
});
try {
  const page = await browser.newPage();
  await page.setContent('<!doctype html><title>movie</title><body></body>');
  const seen = await page.evaluate(async (b64) => {
    const bytes = Uint8Array.from(atob(b64), c => c.charCodeAt(0));
    const video = document.createElement('video');
    video.muted = true;
    video.playsInline = true;
    document.body.appendChild(video);
    const canPlay = video.canPlayType('video/mp4; codecs="avc1.640028"');
    video.src = URL.createObjectURL(new Blob([bytes], {type: 'video/mp4'}));
    await new Promise((resolve, reject) => {
      video.onloadedmetadata = resolve;
      video.onerror = () => reject(new Error(`media error ${video.error && video.error.code}: ` +
                                             `${video.error && video.error.message}`));
    });
    let presented = 0;
    const count = (now, meta) => {
      presented = Math.max(presented, meta.presentedFrames);
      video.requestVideoFrameCallback(count);
    };
    video.requestVideoFrameCallback(count);
    const ended = new Promise((resolve, reject) => {
      video.onended = resolve;
      video.onerror = () => reject(new Error(`media error while playing: ${video.error.message}`));
      setTimeout(() => reject(new Error('playback did not end within 60 s')), 60000);
    });
    await video.play();
    await ended;
    const q = video.getVideoPlaybackQuality();
    return {canPlay, width: video.videoWidth, height: video.videoHeight,
            duration: video.duration, ended: video.ended, presented,
            decoded: q.totalVideoFrames, dropped: q.droppedVideoFrames};
  }, readFileSync(file).toString('base64'));
  console.log(JSON.stringify(seen));
} catch (e) {
  console.error(`play_movie: ${e.message}`);
  process.exitCode = 1;
} finally {
  await browser.close();
}
