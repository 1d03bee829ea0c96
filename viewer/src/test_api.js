// window.exoView: the page's state for scripts and tests (tests/viewer), read from the scene
// graph and the charts themselves, not from the data they were given.
export function installTestApi(p) {
  window.exoView = {
    ready: true,
    loadTimes: p.loadTimes,
    buckets: p.buckets,
    manifest: p.main.manifest,
    ghostManifest: p.ghost ? p.ghost.manifest : null,
    seek(t) { p.timeline.set(t); return { t: p.state.t, row: p.state.row, ghostRow: p.state.ghostRow }; },
    time() { return { t: p.state.t, row: p.state.row, ghostRow: p.state.ghostRow }; },
    jointAngles() { return p.bodies.jointAngles(); },
    ghostJointAngles() { return p.ghostBodies ? p.ghostBodies.jointAngles() : null; },
    ghostOpacities() { return p.ghostBodies ? p.ghostBodies.opacities() : null; },
    opacities() { return p.bodies.opacities(); },
    arrows() { return p.arrows.state(); },
    reference() { return p.reference.state(); },
    targetAngles() { return p.bodies.targetAngles(); },
    plotPointCounts() { return p.plots.pointCounts(); },
    seriesData(chart, column, ghost) { return p.plots.seriesData(chart, column, ghost); },
    zoom(t0, t1) { p.plots.zoom(t0, t1); return p.plots.pointCounts(); },
    showAll() { p.plots.showAll(); return p.plots.pointCounts(); },
    ghostOffset() { return p.ghostBodies ? p.ghostBodies.group.position.toArray() : null; },
    events() { return p.main.manifest.events; },
    play() { p.timeline.play(); },
    pause() { p.timeline.pause(); },
    // Frames drawn per second while playing for `ms` milliseconds (scripts/view-load-figures).
    async measurePlayback(ms, speed = 1) {
      p.timeline.speed = speed;
      let frames = 0;
      const count = () => { frames += 1; if (p.timeline.playing) requestAnimationFrame(count); };
      p.timeline.set(p.main.time[0]);
      p.timeline.play();
      requestAnimationFrame(count);
      await new Promise((r) => setTimeout(r, ms));
      p.timeline.pause();
      return { frames, fps: (1000 * frames) / ms };
    },
  };
}
