// Kirchhoff report: interactive plots of the data in #report-data, drawn with uPlot.
// Values arrive in SI; each variable is shown in its display unit (value / factor).
(function () {
  "use strict";
  var DATA = JSON.parse(document.getElementById("report-data").textContent);
  var PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"];

  // Numbers under the cursor: 5 significant digits, never "-0".
  function fmtValue(v) {
    if (v == null || !isFinite(v)) return "—";
    if (v === 0 || Math.abs(v) < 1e-300) return "0";
    var a = Math.abs(v);
    var s = (a >= 1e5 || a < 1e-3) ? v.toExponential(4) : String(Number(v.toPrecision(5)));
    return s === "-0" ? "0" : s;
  }

  // Digits after the leading one that the step needs: 0 for 0.02, 1 for 0.025.
  function stepDigits(step) {
    var e = Math.floor(Math.log10(step) + 1e-9);
    var m = step / Math.pow(10, e);
    for (var d = 0; d < 6; d++) {
      var scaled = m * Math.pow(10, d);
      if (Math.abs(scaled - Math.round(scaled)) < 1e-6 * scaled) return { exp: e, extra: d };
    }
    return { exp: e, extra: 6 };
  }

  // Tick labels: as many decimals as the tick step needs (uPlot's steps may be
  // 2.5·10^k), zero written "0".
  function fmtTicks(u, splits) {
    var step = splits.length > 1 ? Math.abs(splits[1] - splits[0]) : 1;
    var mag = 0;
    splits.forEach(function (v) { mag = Math.max(mag, Math.abs(v)); });
    var sd = stepDigits(step);
    var stepExp = sd.exp - sd.extra;
    return splits.map(function (v) {
      if (Math.abs(v) < 1e-6 * step) return "0";
      if (mag >= 1e5 || mag < 1e-3) {
        var e = Math.floor(Math.log10(Math.abs(v)));
        return v.toExponential(Math.max(0, e - stepExp));
      }
      return v.toFixed(Math.max(0, -stepExp));
    });
  }

  // Wheel zooms the time axis around the cursor; Shift+drag pans it.
  function zoomPan(xMin, xMax) {
    return {
      hooks: {
        ready: function (u) {
          var over = u.over;
          over.addEventListener("wheel", function (e) {
            e.preventDefault();
            var x = u.posToVal(u.cursor.left, "x");
            var lo = u.scales.x.min, hi = u.scales.x.max;
            var f = e.deltaY < 0 ? 0.8 : 1.25;
            u.setScale("x", { min: Math.max(xMin, x - (x - lo) * f), max: Math.min(xMax, x + (hi - x) * f) });
          }, { passive: false });
          over.addEventListener("mousedown", function (e) {
            if (!e.shiftKey) return;
            e.stopPropagation();
            e.preventDefault();
            var x0 = e.clientX, lo = u.scales.x.min, hi = u.scales.x.max;
            var width = over.getBoundingClientRect().width;
            function move(ev) {
              var dx = (ev.clientX - x0) / width * (hi - lo);
              var a = lo - dx, b = hi - dx;
              if (a < xMin) { b += xMin - a; a = xMin; }
              if (b > xMax) { a -= b - xMax; b = xMax; }
              u.setScale("x", { min: a, max: b });
            }
            function up() {
              document.removeEventListener("mousemove", move);
              document.removeEventListener("mouseup", up);
            }
            document.addEventListener("mousemove", move);
            document.addEventListener("mouseup", up);
          }, true);
        }
      }
    };
  }

  function el(tag, attrs, text) {
    var e = document.createElement(tag);
    Object.keys(attrs || {}).forEach(function (k) { e.setAttribute(k, attrs[k]); });
    if (text != null) e.textContent = text;
    return e;
  }

  function plotWidth() {
    var main = document.querySelector("main");
    return Math.max(480, Math.min(1100, (main ? main.clientWidth : 1000) - 20));
  }

  // ---------------------------------------------------------------- time plots
  function transient(T) {
    var vars = T.vars;
    var charts = [];
    var unitBar = document.getElementById("unit-bar");
    var plots = document.getElementById("plots");
    var unitOf = function (v) { return v.units[v.unit]; };

    // one unit menu per dimension: it sets the unit of every variable of that dimension
    var dims = [];
    vars.forEach(function (v) { if (dims.indexOf(v.dim) < 0) dims.push(v.dim); });
    dims.forEach(function (dim) {
      var members = vars.filter(function (v) { return v.dim === dim; });
      var first = members[0];
      if (first.units.length < 2) return;
      var label = el("label", { "class": "unit-choice" }, dim + " shown in ");
      var sel = el("select", { "data-dim": dim });
      first.units.forEach(function (u, k) {
        var o = el("option", { value: String(k) }, u.name);
        if (k === first.unit) o.selected = true;
        sel.appendChild(o);
      });
      sel.addEventListener("change", function () {
        var name = first.units[Number(sel.value)].name;
        members.forEach(function (v) {
          var k = v.units.findIndex(function (u) { return u.name === name; });
          if (k >= 0) v.unit = k;
        });
        redraw();
      });
      label.appendChild(sel);
      unitBar.appendChild(label);
    });

    function build(card, panel) {
      var old = card.querySelector(".chart");
      if (old) old.remove();
      var chartDiv = el("div", { "class": "chart" });
      card.appendChild(chartDiv);
      var data = [T.time];
      var series = [{ label: "time", value: function (u, v) { return v == null ? "—" : fmtValue(v) + " s"; } }];
      var units = [];
      panel.forEach(function (i, k) {
        var v = vars[i], unit = unitOf(v);
        if (units.indexOf(unit.name) < 0) units.push(unit.name);
        data.push(v.values.map(function (x) { return x / unit.factor; }));
        series.push({
          label: v.name,
          stroke: PALETTE[k % PALETTE.length],
          width: 1.5,
          value: (function (name) { return function (u, y) { return y == null ? "—" : fmtValue(y) + " " + name; }; })(unit.name)
        });
      });
      var x0 = T.time[0], x1 = T.time[T.time.length - 1];
      var yLabel = "[" + units.join(", ") + "]";
      // uPlot draws the axes on a canvas: the label is also kept where tools can read it
      chartDiv.setAttribute("data-y-label", yLabel);
      var opts = {
        width: plotWidth(),
        height: 300,
        series: series,
        scales: { x: { time: false } },
        axes: [
          { label: "time [s]", values: fmtTicks },
          { label: yLabel, values: fmtTicks, size: 70 }
        ],
        cursor: { drag: { x: true, y: false } },
        plugins: [zoomPan(x0, x1)]
      };
      var chart = new uPlot(opts, data, chartDiv);
      chartDiv.setAttribute("data-traces", panel.map(function (i) { return vars[i].name; }).join(","));
      return chart;
    }

    function addCard(panel) {
      var card = el("div", { "class": "card" });
      var head = el("div", { "class": "card-head" });
      var add = el("select", { "class": "overlay" });
      add.appendChild(el("option", { value: "" }, "overlay a variable…"));
      vars.forEach(function (v, i) { add.appendChild(el("option", { value: String(i) }, v.name)); });
      head.appendChild(add);
      card.appendChild(head);
      plots.appendChild(card);
      var entry = { card: card, panel: panel.slice(), chart: null };
      add.addEventListener("change", function () {
        var i = Number(add.value);
        if (add.value !== "" && entry.panel.indexOf(i) < 0) {
          entry.panel.push(i);
          entry.chart.destroy();
          entry.chart = build(card, entry.panel);
        }
        add.value = "";
      });
      entry.chart = build(card, entry.panel);
      charts.push(entry);
    }

    function redraw() {
      charts.forEach(function (c) { c.chart.destroy(); c.chart = build(c.card, c.panel); });
    }

    T.panels.forEach(addCard);
  }

  // --------------------------------------------------------------------- sweep
  function sweep(S) {
    var host = document.getElementById("sweep-plots");
    var positive = S.values.every(function (v) { return v > 0; });
    var ratio = S.values.length > 1 ? S.values[S.values.length - 1] / S.values[0] : 1;
    var log = positive && ratio > 50;
    // red marks the unstable points: the modes take the other colours
    var colours = PALETTE.filter(function (c) { return c !== "#d62728"; });
    function chart(key, label, unit) {
      var data = [S.values];
      var series = [{ label: S.label, value: function (u, v) { return fmtValue(v); } }];
      S.series.forEach(function (m, k) {
        data.push(m[key]);
        series.push({
          label: "mode " + m.index,
          stroke: colours[k % colours.length],
          width: 0,
          paths: function () { return null; },
          points: { show: true, size: 6, fill: colours[k % colours.length] },
          value: function (u, v) { return v == null ? "—" : fmtValue(v) + (unit ? " " + unit : ""); }
        });
        // the mode's unstable points again, as red rings over the dots
        if (m.stable.some(function (st) { return st === false; })) {
          data.push(m[key].map(function (v, i) { return m.stable[i] === false ? v : null; }));
          series.push({
            label: "mode " + m.index + " unstable",
            stroke: "#d50000",
            width: 0,
            paths: function () { return null; },
            points: { show: true, size: 11, width: 2, stroke: "#d50000", fill: "rgba(0,0,0,0)" },
            value: function (u, v) { return v == null ? "—" : fmtValue(v) + (unit ? " " + unit : ""); }
          });
        }
      });
      var div = el("div", { "class": "chart", "data-traces": S.series.map(function (m) { return "mode " + m.index; }).join(",") });
      host.appendChild(div);
      return new uPlot({
        width: plotWidth(), height: 300, series: series,
        scales: { x: { time: false, distr: log ? 3 : 1 } },
        axes: [{ label: S.label, values: fmtTicks }, { label: label, values: fmtTicks, size: 70 }],
        cursor: { drag: { x: true, y: false } },
        plugins: [zoomPan(S.values[0], S.values[S.values.length - 1])]
      }, data, div);
    }
    chart("freq", "frequency [Hz]", "Hz");
    chart("zeta", "damping ratio ζ", "");
  }

  if (DATA.transient) transient(DATA.transient);
  if (DATA.sweep) sweep(DATA.sweep);
  document.body.setAttribute("data-ready", "1");
})();
