// The mission graph: containers drawn as boxes holding their children in a column (in the
// order the machine runs them), transitions to the next child as arrows, jumps to other
// children on lanes at the right, exits to the container's outcomes on lanes at the left
// ending in outcome pills. Active states are lit and the last outcome of each state is marked.
"use strict";

const G = {
  leafH: 28, headH: 24, pad: 10, gap: 26, lane: 12, pillH: 18, font: 12, small: 10.5,
};

const measureCtx = document.createElement("canvas").getContext("2d");
function textW(text, size, bold) {
  measureCtx.font = `${bold ? "600 " : ""}${size}px system-ui, sans-serif`;
  return measureCtx.measureText(text).width;
}

function joinPath(parent, name) {
  return parent ? `${parent}/${name}` : name;
}

// Children in running order: breadth-first from the initial child along transitions.
function runOrder(node) {
  const names = node.children.map((c) => c.name);
  const start = node.initial && names.includes(node.initial) ? node.initial : names[0];
  const seen = new Set();
  const order = [];
  const queue = start ? [start] : [];
  while (queue.length) {
    const n = queue.shift();
    if (seen.has(n)) continue;
    seen.add(n);
    order.push(n);
    for (const t of node.transitions || []) {
      if (t.from === n && !t.to_outcome && !seen.has(t.to)) queue.push(t.to);
    }
  }
  for (const n of names) if (!seen.has(n)) order.push(n);
  return order.map((n) => node.children.find((c) => c.name === n));
}

// Sizes every node (w, h) and places children (x, y relative to the parent).
function layout(node, path) {
  node.path = path;
  const kids = node.children || [];
  if (!kids.length) {
    node.w = Math.max(96, textW(node.name, G.font, true) + 24);
    node.h = G.leafH;
    return node;
  }
  const order = runOrder(node);
  order.forEach((c) => layout(c, joinPath(path, c.name)));
  const index = new Map(order.map((c, i) => [c.name, i]));
  const trans = node.transitions || [];
  // Lanes: one per container outcome reached (left), one per jump (right).
  node.outLanes = node.outcomes.filter((o) => trans.some((t) => t.to_outcome && t.to === o));
  node.jumps = [];
  node.steps = new Map(); // child index → labels of transitions to the next child
  for (const t of trans) {
    if (t.to_outcome) continue;
    const a = index.get(t.from), b = index.get(t.to);
    if (a === undefined || b === undefined) continue;
    if (b === a + 1) {
      if (!node.steps.has(a)) node.steps.set(a, []);
      node.steps.get(a).push(t.outcome);
    } else {
      const same = node.jumps.find((j) => j.a === a && j.b === b);
      if (same) same.labels.push(t.outcome);
      else node.jumps.push({ a, b, labels: [t.outcome], from: t.from });
    }
  }
  // Room for the labels next to the lanes: the widest label on each side.
  const widest = (labels) => Math.max(0, ...labels.map((l) => textW(l, G.small))) + 10;
  node.leftLabelW = widest(trans.filter((t) => t.to_outcome).map((t) => t.outcome));
  node.rightLabelW = widest(node.jumps.map((j) => j.labels.join(" | ")));
  const left = node.outLanes.length ? node.outLanes.length * G.lane + node.leftLabelW : 0;
  const right = node.jumps.length ? node.jumps.length * G.lane + node.rightLabelW : 0;
  const colW = Math.max(...order.map((c) => c.w));
  const title = `${node.name}  ${node.kind}`;
  let y = G.headH + G.pad;
  order.forEach((c, i) => {
    c.x = G.pad + left + (colW - c.w) / 2;
    c.y = y;
    y += c.h + (i < order.length - 1 ? G.gap : G.pad);
  });
  node.order = order;
  node.colX = G.pad + left;
  node.colW = colW;
  node.bodyBottom = y;
  const pillsH = node.outLanes.length ? node.outLanes.length * (G.pillH + 6) + 4 : 0;
  const pillsW = node.outLanes.length
    ? Math.max(...node.outLanes.map((o, k) => G.pad + k * G.lane + textW(o, 11) + 20)) : 0;
  node.w = Math.max(G.pad * 2 + left + colW + right, textW(title, G.font, true) + 24, pillsW + G.pad);
  node.h = y + pillsH;
  return node;
}

class GraphView {
  constructor(svg, onSelect) {
    this.svg = svg;
    this.onSelect = onSelect;
    this.boxes = new Map();   // path → element of the state's box
    this.edges = [];          // {el, label, path, outcome}
    this.root = null;
  }

  setStructure(root) {
    this.svg.replaceChildren();
    this.boxes.clear();
    this.edges = [];
    if (!root || !root.name) {
      const t = svgEl("text", { x: 10, y: 24, class: "graph-empty" }, this.svg);
      t.textContent = "no structure";
      this.svg.setAttribute("viewBox", "0 0 300 40");
      return;
    }
    this.root = layout(root, root.name);
    const defs = svgEl("defs", {}, this.svg);
    for (const [id, cls] of [["arrow", "arrowhead"], ["arrow-hot", "arrowhead hot"]]) {
      const m = svgEl("marker", { id, viewBox: "0 0 10 10", refX: 9, refY: 5, markerWidth: 7, markerHeight: 7, orient: "auto-start-reverse" }, defs);
      svgEl("path", { d: "M0,0L10,5L0,10Z", class: cls }, m);
    }
    this.root.x = 4;
    this.root.y = 4;
    this.draw(this.root, this.svg, 0);
    this.svg.setAttribute("viewBox", `0 0 ${this.root.w + 8} ${this.root.h + 8}`);
    this.svg.style.maxWidth = `${Math.max(this.root.w + 8, 320) * 1.25}px`;
  }

  edge(parent, d, path, outcome, labelXY, labelText, anchor) {
    const el = svgEl("path", { d, class: "edge", "marker-end": "url(#arrow)" }, parent);
    let label = null;
    if (labelText) {
      label = svgEl("text", { x: labelXY[0], y: labelXY[1], class: "edge-label", "text-anchor": anchor || "start" }, parent);
      label.textContent = labelText;
    }
    this.edges.push({ el, label, path, outcomes: outcome });
  }

  draw(node, parent, depth) {
    const g = svgEl("g", { transform: `translate(${node.x},${node.y})` }, parent);
    const leaf = !(node.children && node.children.length);
    const box = svgEl("rect", {
      width: node.w, height: node.h, rx: leaf ? 8 : 6,
      class: leaf ? "state" : `container depth-${depth % 3}${node.kind === "Concurrence" ? " concurrence" : ""}`,
      "data-path": node.path,
    }, g);
    const keys = (node.input_keys || []).map((k) => `in  ${k.name}: ${k.type_name}`)
      .concat((node.output_keys || []).map((k) => `out ${k.name}: ${k.type_name}`));
    svgEl("title", {}, g).textContent = `${node.path} (${node.kind})\noutcomes: ${node.outcomes.join(", ")}` +
      (keys.length ? `\n${keys.join("\n")}` : "");
    g.addEventListener("click", (e) => { e.stopPropagation(); this.onSelect(node); });
    this.boxes.set(node.path, box);
    if (leaf) {
      const t = svgEl("text", { x: node.w / 2, y: 18, class: "state-name", "text-anchor": "middle" }, g);
      t.textContent = node.name;
      return;
    }
    const title = svgEl("text", { x: 8, y: 16, class: "container-name" }, g);
    title.textContent = node.name;
    const kind = svgEl("tspan", { class: "container-kind", dx: 6 }, title);
    kind.textContent = node.kind;

    const edgesG = svgEl("g", {}, g);
    node.order.forEach((c) => this.draw(c, g, depth + 1));
    const mid = (c) => c.x + c.w / 2;
    // Steps to the next child.
    for (const [i, labels] of node.steps) {
      const a = node.order[i], b = node.order[i + 1];
      const x = Math.min(mid(a), mid(b));
      this.edge(edgesG, `M${x},${a.y + a.h}V${b.y - 1}`, a.path, labels,
        [x + 5, a.y + a.h + G.gap / 2 + 4], labels.join(" | "));
    }
    // Jumps on the right.
    const rightX = node.colX + node.colW;
    const fromSame = new Map();
    node.jumps.forEach((j, k) => {
      const a = node.order[j.a], b = node.order[j.b];
      const nth = fromSame.get(j.a) || 0;
      fromSame.set(j.a, nth + 1);
      const lx = rightX + node.rightLabelW + (k + 0.5) * G.lane;
      // Out low, in high, the label under the outgoing stub.
      const ya = a.y + a.h / 2 + 6, yb = b.y + b.h / 2 - 6;
      const ax = a.x + a.w, bx = b.x + b.w;
      this.edge(edgesG, `M${ax},${ya}H${lx}V${yb}H${bx + 1}`, a.path, j.labels,
        [ax + 4, ya + 11 + 11 * nth], j.labels.join(" | "));
    });
    // Exits to the container's outcomes on the left, ending in pills.
    const pillTop = node.bodyBottom;
    node.outLanes.forEach((o, k) => {
      const lx = G.pad + k * G.lane + G.lane / 2;
      const row = node.outLanes.length - 1 - k;
      const py = pillTop + row * (G.pillH + 6);
      const pill = svgEl("g", { transform: `translate(${lx - 6},${py})` }, g);
      const w = textW(o, 11) + 16;
      svgEl("rect", { width: w, height: G.pillH, rx: G.pillH / 2, class: "outcome-pill", "data-outcome": `${node.path}:${o}` }, pill);
      const t = svgEl("text", { x: w / 2, y: 13, "text-anchor": "middle", class: "outcome-text" }, pill);
      t.textContent = o;
      const sources = (node.transitions || []).filter((t2) => t2.to_outcome && t2.to === o);
      const byChild = new Map();
      for (const t2 of sources) {
        if (!byChild.has(t2.from)) byChild.set(t2.from, []);
        byChild.get(t2.from).push(t2.outcome);
      }
      for (const [from, labels] of byChild) {
        const c = node.order.find((ch) => ch.name === from);
        if (!c) continue;
        const y = c.y + c.h / 2 + (k - (node.outLanes.length - 1) / 2) * 13;
        this.edge(edgesG, `M${c.x},${y}H${lx}V${py - 1}`, c.path, labels,
          [c.x - 4, y - 3], labels.join(" | "), "end");
      }
    });
  }

  // Marks the state whose details are shown (none: `null`).
  select(path) {
    for (const [p, box] of this.boxes) box.classList.toggle("selected", p === path);
  }

  // Lights the active states and the transitions their last outcomes took.
  update(status) {
    const active = new Set(status.active || []);
    for (const [path, box] of this.boxes) {
      box.classList.toggle("active", active.has(path));
      box.classList.toggle("leaf-active", path === status.active_leaf);
      box.classList.toggle("preempting", (status.preempting || []).includes(path));
    }
    const last = status.last_outcomes || {};
    for (const e of this.edges) {
      const hot = e.outcomes.includes(last[e.path]);
      e.el.classList.toggle("hot", hot);
      e.el.setAttribute("marker-end", hot ? "url(#arrow-hot)" : "url(#arrow)");
      if (e.label) e.label.classList.toggle("hot", hot);
    }
  }
}

window.GraphView = GraphView;
