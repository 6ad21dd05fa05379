"""The style and the script of an HTML report, written out here (no library, no request).

The script only enhances a page that is complete without it: it sorts the table by a clicked
header, filters rows by friction and by thresholds on the margins, highlights a grasp in the
picture when its row or its drawing is hovered or clicked, shows its coordinates (in part
units and, when the part's unit is known, metres), normals and margins, and copies the
selected grasp's record to the clipboard.
"""

from __future__ import annotations

__all__ = ["INDEX_SCRIPT", "INDEX_STYLE", "PLANS_SCRIPT", "SCRIPT", "STYLE"]

STYLE = """
body{font:14px/1.4 system-ui,sans-serif;margin:1.5em auto;max-width:72em;padding:0 1em;
color:#111827}
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:1.5em}
dl.facts{display:grid;grid-template-columns:max-content auto;gap:.1em 1em}
dl.facts dt{color:#4b5563}dl.facts dd{margin:0}
svg.picture{width:100%;max-height:36em;background:#f9fafb;border:1px solid #e5e7eb}
svg.picture path,svg.picture circle,.grasp path,.grasp circle{vector-effect:non-scaling-stroke}
.part{fill:#dbeafe;stroke:#1e3a8a;stroke-width:1.2;fill-rule:evenodd}
.sample{fill:none;stroke:#6b7280;stroke-width:3;stroke-linecap:round;opacity:.6}
.center{fill:none;stroke:#1e3a8a;stroke-width:1.2}
.scale{fill:none;stroke:#111827;stroke-width:1.5}
.scale-label{fill:#111827;dominant-baseline:central}
.grasp{opacity:.16}.grasp.best,.grasp:target,.grasp.hl,.grasp.sel{opacity:1}
.grasp.off{display:none}use.top{pointer-events:none}
.cone{fill:#fdba74;stroke:#c2410c;stroke-width:1;fill-opacity:.6}
.normal{fill:none;stroke:#111827;stroke-width:1.4}.head{fill:#111827}
.finger{fill:#dc2626;stroke:#fff;stroke-width:1.2}
.tip{fill:#a7f3d0;stroke:#047857;stroke-width:1;fill-opacity:.7}
.jaw{fill:#a7f3d0;stroke:#047857;stroke-width:1;fill-opacity:.8}
.jaw-open{fill:none;stroke:#047857;stroke-width:1;stroke-dasharray:4 3;display:none}
.jaw-band{fill:#16a34a;fill-opacity:.15;stroke:#16a34a;stroke-width:1}
.jaw-ray{fill:none;stroke:#16a34a;stroke-width:1;opacity:.6}
.jaw-band,.jaw-ray{display:none}
.grasp.hl .jaw-open,.grasp.sel .jaw-open,.grasp:target .jaw-open,.grasp.hl .jaw-band,
.grasp.sel .jaw-band,.grasp:target .jaw-band,.grasp.hl .jaw-ray,.grasp.sel .jaw-ray,
.grasp:target .jaw-ray{display:inline}
.region{fill:none;stroke:#16a34a;stroke-width:6;stroke-linecap:round;opacity:.55}
.num{fill:#dc2626;font-weight:bold;text-anchor:middle;dominant-baseline:central}
table.grasps{border-collapse:collapse;margin-top:.5em;font-variant-numeric:tabular-nums}
table.grasps th,table.grasps td{border-bottom:1px solid #e5e7eb;padding:.2em .6em;text-align:right}
table.grasps th{background:#f3f4f6;position:sticky;top:0}
table.grasps th[aria-sort=ascending]::after{content:" \\25B2"}
table.grasps th[aria-sort=descending]::after{content:" \\25BC"}
.js table.grasps th{cursor:pointer}.js table.grasps tbody tr{cursor:pointer}
tr.hl{background:#fef3c7}tr.sel{background:#fde68a}
.unit{color:#6b7280;font-weight:normal}
form.filters{display:flex;flex-wrap:wrap;gap:.4em 1.2em;margin:.8em 0}
form.filters input[type=number]{width:6em}
.tooltip{position:fixed;z-index:9;background:#111827;color:#f9fafb;padding:.4em .6em;
border-radius:4px;font:12px/1.35 ui-monospace,monospace;white-space:pre;pointer-events:none}
pre.detail{background:#f3f4f6;padding:.6em;overflow:auto;min-height:2em}
.legend{color:#4b5563}
.panels{display:grid;gap:.6em}.panels.n2{grid-template-columns:repeat(2,1fr)}
.panels.n3{grid-template-columns:repeat(3,1fr)}.panels.n4{grid-template-columns:repeat(4,1fr)}
figure.panel{margin:0;min-width:0}figure.panel figcaption{font-size:.9em;color:#374151}
svg.panel{display:block;max-height:none}table.compare td:nth-child(2){text-align:left}
[hidden]{display:none!important}
"""

SCRIPT = r"""
(function () {
  "use strict";
  document.documentElement.className += " js";
  function num(s) {
    return s === "Infinity" ? Infinity : s === "-Infinity" ? -Infinity : parseFloat(s);
  }
  function fmt(x) {
    if (typeof x !== "number") return String(x);
    if (x === 0 || (Math.abs(x) >= 1e-3 && Math.abs(x) < 1e5)) return String(+x.toPrecision(5));
    return x.toExponential(4);
  }
  function on(el, type, f) { el.addEventListener(type, f); }
  function list(x) { return Array.prototype.slice.call(x); }
  function pair(p) { return "(" + fmt(p[0]) + ", " + fmt(p[1]) + ")"; }
  function setup(sec) {
    var pre = sec.dataset.prefix;
    var byId = function (s) { return document.getElementById(pre + s); };
    var data = JSON.parse(byId("data").textContent);
    var table = byId("table"), tbody = table.tBodies[0], heads = list(table.tHead.rows[0].cells);
    var tip = byId("tip"), detail = byId("detail"), copy = byId("copy"), form = byId("filters");
    var status = byId("status"), selected = 0;
    var rows = list(tbody.rows).filter(function (r) { return r.id; });
    var col = {};
    heads.forEach(function (th, i) { col[th.dataset.key] = i; });
    form.hidden = false; copy.hidden = false; detail.hidden = false;
    function group(rank) { return byId("g" + rank); }
    function lines(rank) {
      var r = data.grasps[rank - 1], mm = data.mm_per_unit, u = data.unit, out = [];
      out.push("grasp #" + rank + (r.force_closure ? ", force-closure" : ", not force-closure"));
      r.points.forEach(function (p, i) {
        var m = mm ? "  = " + pair([p[0] * mm / 1000, p[1] * mm / 1000]) + " m" : "";
        out.push("finger " + (i + 1) + ": " + pair(p) + " " + u + m +
                 "  normal " + pair(r.normals[i]));
      });
      if (r.fingertips)
        out.push("fingertip centres: " + r.fingertips.map(pair).join(" ") + " " + u);
      if (r.jaw) out.push("jaw: centre " + pair(r.jaw.center) + " " + u + ", axis " +
                          fmt(r.jaw.theta_deg) + " deg, opening " + fmt(r.jaw.opening) + " " + u);
      out.push("epsilon " + fmt(r.epsilon) + "  epsilon_linf " + fmt(r.epsilon_linf) +
               "  least friction " + data.least[rank - 1]);
      if (r.normal_tolerance_deg !== undefined)
        out.push("normal tolerance " + fmt(r.normal_tolerance_deg) + " deg");
      if (r.tolerance !== undefined) out.push("region tolerance " + fmt(r.tolerance) + " " + u);
      var j = r.jaw_region;
      if (j && j.offset) out.push("certified offsets " + j.offset.map(fmt).join(" to ") + " " +
                                  u + ", angles " + j.angle_deg.map(fmt).join(" to ") + " deg");
      if (r.pfc)
        out.push("P(closure) " + fmt(r.pfc.value) + " [" + r.pfc.ci.map(fmt).join(", ") + "]");
      if (r.task) {
        var t = "required force " + fmt(r.task.required_force_n) + " N";
        if (r.task.holds !== null) t += ", margin " + fmt(r.task.task_margin) +
                                        (r.task.holds ? ", holds" : ", does not hold");
        out.push(t);
      }
      return out.join("\n");
    }
    function mark(rank, cls, on) {  // on top: a copy (<use>); never move the element
      var g = group(rank), r = byId("r" + rank), top = byId("top-" + cls), h = "#" + g.id;
      g.classList.toggle(cls, on); r.classList.toggle(cls, on);
      if (on) top.setAttribute("href", h);
      else if (top.getAttribute("href") === h) top.removeAttribute("href");
    }
    function hover(rank, ev) {
      mark(rank, "hl", true);
      tip.textContent = lines(rank); tip.hidden = false; move(ev);
    }
    function move(ev) {
      var x = ev.clientX + 14, y = ev.clientY + 14, w = tip.offsetWidth, h = tip.offsetHeight;
      if (x + w > window.innerWidth) x = Math.max(0, ev.clientX - w - 14);
      if (y + h > window.innerHeight) y = Math.max(0, ev.clientY - h - 14);
      tip.style.left = x + "px"; tip.style.top = y + "px";
    }
    function leave(rank) { mark(rank, "hl", false); tip.hidden = true; }
    function select(rank) {
      if (selected) mark(selected, "sel", false);
      selected = selected === rank ? 0 : rank;
      if (selected) mark(selected, "sel", true);
      detail.textContent = selected ? lines(selected) : "Click a row or a grasp to select it.";
      copy.disabled = !selected;
    }
    function wire(el, rank) {
      on(el, "mouseenter", function (ev) { hover(rank, ev); });
      on(el, "mousemove", move);
      on(el, "mouseleave", function () { leave(rank); });
      on(el, "click", function (ev) { ev.preventDefault(); select(rank); });
    }
    rows.forEach(function (tr) {
      var rank = +tr.dataset.rank, g = group(rank);
      tr.tabIndex = 0;
      wire(tr, rank);
      on(tr, "keydown", function (ev) { if (ev.key === "Enter") select(rank); });
      if (g) wire(g, rank);
    });
    heads.forEach(function (th, i) {
      th.tabIndex = 0;
      function go() { sortBy(i, th); }
      on(th, "click", go);
      on(th, "keydown", function (ev) { if (ev.key === "Enter") go(); });
    });
    function sortBy(i, th) {
      var dir = th.getAttribute("aria-sort") === "ascending" ? -1 : 1;
      var text = th.dataset.type === "text";
      heads.forEach(function (h) { h.removeAttribute("aria-sort"); });
      th.setAttribute("aria-sort", dir > 0 ? "ascending" : "descending");
      rows.slice().sort(function (a, b) {
        var x = a.cells[i].dataset.v, y = b.cells[i].dataset.v, c;
        if (text) c = x < y ? -1 : x > y ? 1 : 0;
        else {
          x = num(x); y = num(y);
          c = x < y ? -1 : x > y ? 1 : x === y ? 0 : isNaN(x) ? (isNaN(y) ? 0 : 1) : -1;
        }
        return c * dir || (+a.dataset.rank - +b.dataset.rank);
      }).forEach(function (r) { tbody.appendChild(r); });
    }
    var mu = byId("mu"), slider = byId("mu-slider");
    var limits = list(form.querySelectorAll("input[data-key]"));
    function keep(tr) {
      var m = parseFloat(mu.value);
      if (!isNaN(m)) {
        var cell = tr.cells[col.min_friction], v = num(cell.dataset.v);
        if (!(v < m || (v === 0 && m >= 0 && cell.textContent !== "0+"))) return false;
      }
      return limits.every(function (inp) {
        var t = parseFloat(inp.value);
        if (isNaN(t)) return true;
        var v = num(tr.cells[col[inp.dataset.key]].dataset.v);
        return inp.dataset.op === "min" ? v >= t : v <= t;
      });
    }
    function apply() {
      var shown = 0;
      rows.forEach(function (tr) {
        var ok = keep(tr), g = group(tr.dataset.rank);
        tr.hidden = !ok; if (g) g.classList.toggle("off", !ok); if (ok) shown++;
      });
      status.textContent = shown + " of " + rows.length + " grasps shown";
    }
    on(slider, "input", function () { mu.value = slider.value; apply(); });
    on(mu, "input", function () {
      if (!isNaN(parseFloat(mu.value))) slider.value = mu.value; apply();
    });
    limits.forEach(function (inp) { on(inp, "input", apply); });
    on(form, "reset", function () { setTimeout(apply, 0); });
    on(form, "submit", function (ev) { ev.preventDefault(); });
    function say(text) { byId("copied").textContent = text; }
    function fallback(text) {
      var ta = document.createElement("textarea"), ok = false;
      ta.value = text; ta.setAttribute("readonly", "");
      ta.style.position = "fixed"; ta.style.opacity = "0";
      document.body.appendChild(ta); ta.select();
      try { ok = document.execCommand("copy"); } catch (e) { ok = false; }
      document.body.removeChild(ta);
      say(ok ? "copied" : "could not copy: select the text below");
    }
    on(copy, "click", function () {
      if (!selected) return;
      var text = JSON.stringify(data.grasps[selected - 1], null, 1);
      if (navigator.clipboard && navigator.clipboard.writeText)
        navigator.clipboard.writeText(text).then(function () { say("copied"); },
                                                 function () { fallback(text); });
      else fallback(text);
    });
    apply();
  }
  list(document.querySelectorAll("section.plan")).forEach(setup);
})();
"""

INDEX_STYLE = """
svg.thumb{width:56px;height:56px;display:block;background:#f9fafb}
.thumb-part{fill:#dbeafe;stroke:#1e3a8a;stroke-width:1.5;fill-rule:evenodd}
.thumb-finger{fill:#dc2626}
td.failed{color:#b91c1c;font-weight:bold}table.index td.name{text-align:left}
tr[data-failed="1"]{background:#fef2f2}ul.failures{color:#b91c1c}
"""

#: The index's script: sort by a clicked header, filter by name, failures and a margin.
INDEX_SCRIPT = r"""
(function () {
  "use strict";
  document.documentElement.className += " js";
  var byId = function (s) { return document.getElementById(s); };
  var table = byId("index-table"), tbody = table.tBodies[0], heads = table.tHead.rows[0].cells;
  var rows = Array.prototype.slice.call(tbody.rows), form = byId("index-filters");
  var text = byId("index-filter"), show = byId("index-show"), min = byId("index-min");
  var sets = [];
  Array.prototype.forEach.call(heads, function (th, i) {
    if (/^set-/.test(th.getAttribute("data-key"))) sets.push(i);
    if (th.getAttribute("data-type") === "none") return;
    th.tabIndex = 0;
    function go() { sortBy(i, th); }
    th.addEventListener("click", go);
    th.addEventListener("keydown", function (ev) { if (ev.key === "Enter") go(); });
  });
  form.hidden = false;
  function num(s) {
    return s === "Infinity" ? Infinity : s === "-Infinity" ? -Infinity : parseFloat(s);
  }
  function sortBy(i, th) {
    var dir = th.getAttribute("aria-sort") === "ascending" ? -1 : 1;
    var isText = th.getAttribute("data-type") === "text";
    Array.prototype.forEach.call(heads, function (h) { h.removeAttribute("aria-sort"); });
    th.setAttribute("aria-sort", dir > 0 ? "ascending" : "descending");
    rows.map(function (r, k) { return [r, k]; }).sort(function (a, b) {
      var x = a[0].cells[i].getAttribute("data-v"), y = b[0].cells[i].getAttribute("data-v");
      var c;
      if (isText) c = x < y ? -1 : x > y ? 1 : 0;
      else {
        x = num(x); y = num(y);
        c = x < y ? -1 : x > y ? 1 : x === y ? 0 : isNaN(x) ? (isNaN(y) ? 0 : 1) : -1;
        if (isNaN(x) || isNaN(y)) return c || a[1] - b[1];  // no number: last either way
      }
      return c * dir || a[1] - b[1];
    }).forEach(function (p) { tbody.appendChild(p[0]); });
  }
  function apply() {
    var want = text.value.toLowerCase(), which = show.value, m = parseFloat(min.value), n = 0;
    rows.forEach(function (tr) {
      var ok = tr.cells[1].getAttribute("data-v").toLowerCase().indexOf(want) >= 0;
      var failed = tr.getAttribute("data-failed") === "1";
      if (which === "ok") ok = ok && !failed;
      if (which === "failed") ok = ok && failed;
      if (!isNaN(m)) ok = ok && sets.some(function (i) {
        return !heads[i].hidden && num(tr.cells[i].getAttribute("data-v")) >= m;
      });
      tr.hidden = !ok; if (ok) n++;
    });
    byId("index-count").textContent = n + " of " + rows.length + " parts shown";
  }
  [text, show, min].forEach(function (el) { el.addEventListener("input", apply); });
  show.addEventListener("change", apply);
  document.addEventListener("plans", apply);
  form.addEventListener("reset", function () { setTimeout(apply, 0); });
  form.addEventListener("submit", function (ev) { ev.preventDefault(); });
  apply();
})();
"""


#: The plan filter (pages with several plans): hide the elements whose fingers or gripper
#: differ from the chosen ones; a header ``th`` hides its column.
PLANS_SCRIPT = r"""
(function () {
  "use strict";
  var form = document.getElementById("plans-filter");
  if (!form) return;
  var list = function (x) { return Array.prototype.slice.call(x); };
  var sels = list(form.querySelectorAll("select")), out = document.getElementById("plans-count");
  var els = list(document.querySelectorAll("[data-fingers]"));
  function apply() {
    var n = 0, of = 0;
    els.forEach(function (el) {
      var ok = sels.every(function (s) {
        return !s.value || el.getAttribute("data-" + s.dataset.key) === s.value;
      });
      if (el.tagName === "TH") {
        var i = el.cellIndex;
        list(el.closest("table").rows).forEach(function (r) {
          if (r.cells.length > i) r.cells[i].hidden = !ok;
        });
      } else el.hidden = !ok;
      if (el.tagName === "TH" || el.matches("section.plan")) { of++; if (ok) n++; }
    });
    out.textContent = n + " of " + of + " " + out.dataset.noun + " shown";
    document.dispatchEvent(new Event("plans"));
  }
  sels.forEach(function (s) { s.addEventListener("change", apply); });
  form.addEventListener("reset", function () { setTimeout(apply, 0); });
  form.hidden = false;
  apply();
})();
"""
