// Time series with uPlot (npm, served by fdemd as /vendor/uplot): a plot
// that grows as rows come, redrawn at most once a frame, with optional
// vertical markers (the breakdown). The container's data-points attribute
// says how many points it shows (the browser tests read it).
/* global uPlot */
const COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf", "#7f7f7f"];
export const color = k => COLORS[k % COLORS.length];

// series: [{label, scale?, color?, dash?}], axes: {x: label, y: label, y2?: {scale, label}}
export class Plot {
  constructor(container, { title, xLabel, series, yLabel, y2 }) {
    this.container = container;
    this.columns = [[], ...series.map(() => [])];
    this.markers = [];
    const scales = { x: { time: false } };
    const axes = [{ label: xLabel }, { label: yLabel, scale: series[0].scale || "y", size: 60 }];
    if (y2) axes.push({ label: y2.label, scale: y2.scale, side: 1, grid: { show: false }, size: 60 });
    const opts = {
      title, width: Math.max(320, container.clientWidth || 640), height: 260, scales, axes,
      series: [{ label: xLabel }, ...series.map((s, k) => ({ label: s.label, scale: s.scale || "y", stroke: s.color || color(k),
        width: 1.5, dash: s.dash, spanGaps: true, points: { show: false } }))],
      legend: { live: true },
      hooks: { draw: [u => this.drawMarkers(u)] },
    };
    this.plot = new uPlot(opts, this.columns, container);
    this.resize = new ResizeObserver(() => this.plot.setSize({ width: Math.max(320, container.clientWidth), height: 260 }));
    this.resize.observe(container);
    this.pending = false;
  }
  // Appends one row: x and one value per series (null: none).
  push(x, ...ys) {
    const xs = this.columns[0];
    if (xs.length && x <= xs[xs.length - 1]) return; // the stream may repeat what the history gave
    xs.push(x);
    ys.forEach((y, k) => this.columns[k + 1].push(y));
    this.redraw();
  }
  set(columns) { this.columns = columns; this.redraw(); }
  mark(x, label) { this.markers = x == null || !isFinite(x) ? [] : [{ x, label }]; this.redraw(); }
  redraw() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.plot.setData(this.columns);
      this.container.dataset.points = this.columns[0].length;
    });
  }
  drawMarkers(u) {
    const ctx = u.ctx;
    for (const m of this.markers) {
      const x = u.valToPos(m.x, "x", true);
      ctx.save();
      ctx.strokeStyle = "#444"; ctx.setLineDash([4, 4]); ctx.lineWidth = 1;
      ctx.beginPath(); ctx.moveTo(x, u.bbox.top); ctx.lineTo(x, u.bbox.top + u.bbox.height); ctx.stroke();
      ctx.fillStyle = "#222"; ctx.font = `${12 * devicePixelRatio}px sans-serif`;
      ctx.fillText(m.label, x + 4 * devicePixelRatio, u.bbox.top + 14 * devicePixelRatio);
      ctx.restore();
    }
  }
  destroy() { this.resize.disconnect(); this.plot.destroy(); }
}
