// The timeline: play / pause (space), speed, a scrubber over the run's time [s] (arrow keys
// step a row), the time and row, and
// the run's events (faults, supervisor, signal readiness) as marks on the scrubber, each with
// its text as a tooltip. Playback advances simulated time by wall time x speed.
export class Timeline {
  constructor(container, run, events, onTime) {
    this.run = run;
    this.t0 = run.time[0];
    this.t1 = run.time[run.rows - 1];
    this.onTime = onTime;
    this.playing = false;
    this.speed = 1;
    container.innerHTML = `
      <button class="play" title="play / pause (space)">&#9654;</button>
      <select class="speed" title="playback speed">
        <option value="0.1">0.1x</option><option value="0.25">0.25x</option>
        <option value="0.5">0.5x</option><option value="1" selected>1x</option>
        <option value="2">2x</option><option value="5">5x</option><option value="20">20x</option>
      </select>
      <div class="scrub"><div class="marks"></div>
        <input class="slider" type="range" min="0" max="100000" step="1" value="0"></div>
      <span class="clock"></span>`;
    this.button = container.querySelector('.play');
    this.slider = container.querySelector('.slider');
    this.clock = container.querySelector('.clock');
    this.marks = container.querySelector('.marks');
    this.button.addEventListener('click', () => this.toggle());
    container.querySelector('.speed').addEventListener('change', (e) => { this.speed = Number(e.target.value); });
    this.slider.addEventListener('input', () => this.set(this.t0 + (this.t1 - this.t0) * (this.slider.value / 100000)));
    document.addEventListener('keydown', (e) => {
      if (e.target.tagName === 'SELECT' || e.target.tagName === 'INPUT') return;
      if (e.code === 'Space') { e.preventDefault(); this.toggle(); }
      // Left / right arrow: one row back / forward (shift: 80 rows = 1 s at 80 Hz).
      if (e.code === 'ArrowLeft' || e.code === 'ArrowRight') {
        e.preventDefault();
        const step = (e.code === 'ArrowLeft' ? -1 : 1) * (e.shiftKey ? 80 : 1);
        const row = Math.min(this.run.rows - 1, Math.max(0, this.run.rowAt(this.t) + step));
        this.set(this.run.time[row]);
      }
    });
    this.markEvents(events);
    this.t = this.t0;
  }

  markEvents(events) {
    for (const e of events) {
      const mark = document.createElement('div');
      mark.className = `mark mark-${e.kind}`;
      mark.style.left = `${(100 * (e.t_s - this.t0)) / (this.t1 - this.t0 || 1)}%`;
      if (e.end_s !== undefined) mark.style.width = `${(100 * (e.end_s - e.t_s)) / (this.t1 - this.t0 || 1)}%`;
      mark.title = `${e.t_s.toFixed(3)} s: ${e.text}`;
      mark.addEventListener('click', () => this.set(e.t_s));
      this.marks.appendChild(mark);
    }
  }

  set(t) {
    this.t = Math.min(this.t1, Math.max(this.t0, t));
    this.slider.value = String(Math.round((100000 * (this.t - this.t0)) / (this.t1 - this.t0 || 1)));
    const row = this.run.rowAt(this.t);
    this.clock.textContent = `t ${this.t.toFixed(3)} s  row ${row + 1}/${this.run.rows}  task ${this.run.value('task_t_s', row).toFixed(2)} s`;
    this.onTime(this.t, row);
  }

  toggle() { if (this.playing) this.pause(); else this.play(); }

  play() {
    if (this.t >= this.t1) this.set(this.t0);
    this.playing = true;
    this.button.innerHTML = '&#10074;&#10074;';
    let last = performance.now();
    const step = (now) => {
      if (!this.playing) return;
      this.set(this.t + ((now - last) / 1000) * this.speed);
      last = now;
      if (this.t >= this.t1) { this.pause(); return; }
      requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
  }

  pause() {
    this.playing = false;
    this.button.innerHTML = '&#9654;';
  }
}
