// Draws a 2-D slice on a canvas: cells coloured by value (viridis), x/y axes with tick
// values and "name [unit]" titles, and a colour bar. values[i][j]: i along x, j along y.

const VIRIDIS = [
  [68, 1, 84], [72, 40, 120], [62, 74, 137], [49, 104, 142], [38, 130, 142],
  [31, 158, 137], [53, 183, 121], [109, 205, 89], [180, 222, 44], [253, 231, 37],
];
const MISSING = [200, 200, 200];
const MARGIN = { left: 70, right: 90, top: 24, bottom: 56 };

export function colour(t) {
  if (!Number.isFinite(t)) return MISSING;
  const s = Math.min(Math.max(t, 0), 1) * (VIRIDIS.length - 1);
  const k = Math.min(Math.floor(s), VIRIDIS.length - 2);
  const f = s - k;
  return VIRIDIS[k].map((c, i) => Math.round(c + f * (VIRIDIS[k + 1][i] - c)));
}

// Round tick values (1, 2 or 5 × 10^k apart) inside [lo, hi].
export function ticks(lo, hi, count = 5) {
  if (!(hi > lo)) return [lo];
  const raw = (hi - lo) / (count - 1);
  const power = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 2.5, 5, 10].map((m) => m * power).find((s) => s >= raw);
  const out = [];
  for (let t = Math.ceil(lo / step - 1e-9) * step; t <= hi + step * 1e-9; t += step) out.push(Math.abs(t) < step * 1e-9 ? 0 : t);
  return out;
}

export function formatTick(v, digits = 1) {
  if (v === 0) return "0";
  const a = Math.abs(v);
  return a >= 1e4 || a < 1e-2 ? v.toExponential(digits) : String(Number(v.toPrecision(digits + 3)));
}

// A figure read as four digits, as 1.655e+6 rather than 1655000, which would read as exact,
// and 9.727e-6 rather than 0.000009727: the summary's and the charts' captions.
export function fourDigits(v) {
  const text = Math.abs(v) < 1e-3 && v !== 0 ? v.toExponential(3) : v.toPrecision(4);
  return text.replace(/(\.\d*?)0+(?=e|$)/, "$1").replace(/\.(?=e|$)/, "");  // 12.5, not 12.50
}

// Labels for a set of ticks with as few digits as keep them apart (0.00498, 0.00499, 0.005
// would all read 5.0e-3 with one).
export function formatTicks(values) {
  for (let digits = 1; digits <= 8; digits++) {
    const labels = values.map((v) => formatTick(v, digits));
    if (new Set(labels).size === labels.length) return labels;
  }
  return values.map(String);
}

// A grid axis has bounds (a policy's trailing component axis has none); its points are
// evenly spaced, a periodic axis's last point one step short of its upper bound.
export const isGridAxis = (axis) => Number.isFinite(axis.lower) && Number.isFinite(axis.upper);

export function axisPoints(axis) {
  const n = axis.divisions;
  const step = (axis.upper - axis.lower) / (axis.periodic ? n : Math.max(n - 1, 1));
  // a point that should be 0 but for rounding (−0.9 + 10 · 0.09) is 0
  return Array.from({ length: n }, (_, i) => {
    const v = axis.lower + i * step;
    return Math.abs(v) < 1e-9 * Math.abs(step) ? 0 : v;
  });
}

export function axisTitle(axis) {
  if (!axis) return "";
  return axis.unit ? `${axis.name} [${axis.unit}]` : axis.name;
}

function extent(coords) {
  const n = coords.length;
  const half = n > 1 ? (coords[n - 1] - coords[0]) / (n - 1) / 2 : 0.5;
  return [coords[0] - half, coords[n - 1] + half];
}

function finiteRange(values, min, max) {
  if (Number.isFinite(min) && Number.isFinite(max)) return [min, max];
  let lo = Infinity, hi = -Infinity;
  for (const row of values) for (const v of row) {
    if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  }
  return lo <= hi ? [lo, hi] : [0, 1];
}

// slice: {values, coords: {x, y}, min, max}; xAxis / yAxis: {name, unit}.
export function drawHeatmap(canvas, slice, xAxis, yAxis, label = "") {
  const ctx = canvas.getContext("2d");
  const { width, height } = canvas;
  const values = slice.values;
  const xs = slice.coords.x, ys = slice.coords.y;
  const nx = values.length, ny = nx ? values[0].length : 0;
  const [dataMin, dataMax] = finiteRange(values, slice.min, slice.max);
  const [vmin, vmax] = colourRange(dataMin, dataMax);
  const span = vmax - vmin;

  ctx.clearRect(0, 0, width, height);
  ctx.fillStyle = "#fff";
  ctx.fillRect(0, 0, width, height);
  const pw = width - MARGIN.left - MARGIN.right, ph = height - MARGIN.top - MARGIN.bottom;

  // Cells go into an nx×ny image first, then scale up without smoothing.
  const image = new ImageData(Math.max(nx, 1), Math.max(ny, 1));
  let missing = false;
  for (let i = 0; i < nx; i++) for (let j = 0; j < ny; j++) {
    const v = values[i][j];
    if (v === null) missing = true;
    const [r, g, b] = colour(v === null ? NaN : (v - vmin) / span);
    const p = ((ny - 1 - j) * nx + i) * 4; // y grows upwards
    image.data.set([r, g, b, 255], p);
  }
  const cells = new OffscreenCanvas(image.width, image.height);
  cells.getContext("2d").putImageData(image, 0, 0);
  ctx.imageSmoothingEnabled = false;
  ctx.drawImage(cells, MARGIN.left, MARGIN.top, pw, ph);
  ctx.strokeStyle = "#333";
  ctx.strokeRect(MARGIN.left, MARGIN.top, pw, ph);

  ctx.fillStyle = "#222";
  ctx.font = "12px system-ui, sans-serif";
  // The plot box spans half a cell beyond the first and last points (cells are centred on them).
  const [xa, xb] = extent(xs), [ya, yb] = extent(ys);
  ctx.textAlign = "center";
  ctx.textBaseline = "top";
  for (const t of ticks(xs[0], xs[xs.length - 1], 7)) {
    const px = Math.round(MARGIN.left + ((t - xa) / (xb - xa)) * pw);
    ctx.fillRect(px, MARGIN.top + ph, 1, 5);
    ctx.fillText(formatTick(t), px, MARGIN.top + ph + 7);
  }
  ctx.textAlign = "right";
  ctx.textBaseline = "middle";
  for (const t of ticks(ys[0], ys[ys.length - 1], 7)) {
    const py = Math.round(MARGIN.top + ph - ((t - ya) / (yb - ya)) * ph);
    ctx.fillRect(MARGIN.left - 5, py, 5, 1);
    ctx.fillText(formatTick(t), MARGIN.left - 8, py);
  }

  ctx.font = "13px system-ui, sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "bottom";
  ctx.fillText(axisTitle(xAxis), MARGIN.left + pw / 2, height - 6);
  ctx.save();
  ctx.translate(16, MARGIN.top + ph / 2);
  ctx.rotate(-Math.PI / 2);
  ctx.textBaseline = "middle";
  ctx.fillText(axisTitle(yAxis), 0, 0);
  ctx.restore();
  if (label) {
    ctx.textBaseline = "top";
    ctx.fillText(label, MARGIN.left + pw / 2, 4);
  }

  // colour bar
  const bx = width - MARGIN.right + 20, bw = 16;
  for (let k = 0; k < ph; k++) {
    const [r, g, b] = colour(1 - k / (ph - 1));
    ctx.fillStyle = `rgb(${r},${g},${b})`;
    ctx.fillRect(bx, MARGIN.top + k, bw, 1);
  }
  ctx.strokeRect(bx, MARGIN.top, bw, ph);
  ctx.fillStyle = "#222";
  ctx.font = "12px system-ui, sans-serif";
  ctx.textAlign = "left";
  ctx.textBaseline = "middle";
  for (const t of ticks(vmin, vmax)) {
    const py = MARGIN.top + ph - ((t - vmin) / span) * ph;
    ctx.fillText(formatTick(t), bx + bw + 4, py);
  }

  if (missing) { // null: not finite (e.g. infinite time outside the basin)
    ctx.fillStyle = `rgb(${MISSING.join(",")})`;
    ctx.fillRect(bx, MARGIN.top + ph + 12, bw, 12);
    ctx.fillStyle = "#222";
    ctx.fillText("none", bx + bw + 4, MARGIN.top + ph + 18);
  }

  canvas.dataset.title = label;
  canvas.dataset.xLabel = axisTitle(xAxis);
  canvas.dataset.yLabel = axisTitle(yAxis);
  canvas.dataset.min = String(dataMin);
  canvas.dataset.max = String(dataMax);
}

// The values the colour bar spans: the data's range, or about a constant slice's value so
// that its cells take the middle colour (at the bottom, a basin of 1 everywhere read as 0).
export function colourRange(lo, hi) {
  if (hi > lo) return [lo, hi];
  const half = Math.max(Math.abs(lo), 1) / 2;
  return [lo - half, lo + half];
}
