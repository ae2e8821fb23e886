// The map panel: the occupancy grid and the rooms drawn into a canvas (one pixel per cell),
// with an SVG overlay in the same cell coordinates for everything that moves: room labels and
// sequence, inspection poses, dirt, markers, the robot, its path and its goal.
"use strict";

const SVG_NS = "http://www.w3.org/2000/svg";

function svgEl(name, attrs, parent) {
  const el = document.createElementNS(SVG_NS, name);
  for (const [k, v] of Object.entries(attrs || {})) el.setAttribute(k, v);
  if (parent) parent.appendChild(el);
  return el;
}

// Distinct, light colours per room id (golden-angle hues).
function roomHue(id) {
  return (id * 137.508 + 200) % 360;
}

function hslToRgb(h, s, l) {
  s /= 100; l /= 100;
  const k = (n) => (n + h / 30) % 12;
  const a = s * Math.min(l, 1 - l);
  const f = (n) => l - a * Math.max(-1, Math.min(k(n) - 3, Math.min(9 - k(n), 1)));
  return [Math.round(f(0) * 255), Math.round(f(8) * 255), Math.round(f(4) * 255)];
}

function roomRgb(id, status) {
  const h = roomHue(id);
  switch (status) {
    case "unreachable": return [205, 205, 205];
    case "inspected": return hslToRgb(h, 50, 78);
    case "visiting": return hslToRgb(h, 75, 70);
    default: return hslToRgb(h, 35, 90);
  }
}

function roomCss(id) {
  return `hsl(${roomHue(id).toFixed(0)} 55% 45%)`;
}

// Decodes run-length rows into a flat array.
function decodeRows(layer) {
  const out = new Uint32Array(layer.width * layer.height);
  let i = 0;
  for (const row of layer.rows) {
    for (const [value, run] of row) {
      out.fill(value, i, i + run);
      i += run;
    }
  }
  return out;
}

// Map frame (metres) → continuous image coordinates (cells), as core's GridTransform.
function makeTransform(t, fallbackHeight) {
  if (!t) return (x, y) => [x, fallbackHeight - y];
  const c = Math.cos(t.origin.yaw || 0), s = Math.sin(t.origin.yaw || 0);
  return (x, y) => {
    const dx = x - t.origin.x, dy = y - t.origin.y;
    const lx = c * dx + s * dy, ly = -s * dx + c * dy;
    return [lx / t.resolution, t.height - ly / t.resolution];
  };
}

class MapView {
  constructor(wrap) {
    this.wrap = wrap;
    this.canvas = wrap.querySelector("canvas");
    this.svg = wrap.querySelector("svg");
    this.empty = wrap.querySelector(".map-empty");
    this.grid = null;      // decoded occupancy codes
    this.labels = null;    // decoded room labels
    this.width = 0;
    this.height = 0;
    this.toImage = null;
    this.roomStatus = "";  // signature of the statuses the canvas was drawn with
    this.path = [];
    this.pathD = "";
    this.layers = {};
  }

  // Takes the /api/map document.
  setMap(doc) {
    const base = doc.grid || doc.labels;
    if (!base) return;
    this.width = base.width;
    this.height = base.height;
    this.grid = doc.grid ? decodeRows(doc.grid) : null;
    this.labels = doc.labels && doc.labels.width === base.width && doc.labels.height === base.height
      ? decodeRows(doc.labels) : null;
    this.toImage = makeTransform(base.transform, base.height);
    this.metresPerCell = base.transform ? base.transform.resolution : 1;
    this.canvas.width = this.width;
    this.canvas.height = this.height;
    this.svg.setAttribute("viewBox", `0 0 ${this.width} ${this.height}`);
    this.wrap.style.aspectRatio = `${this.width} / ${this.height}`;
    this.empty.hidden = true;
    this.roomStatus = null;
    this.buildLayers();
  }

  buildLayers() {
    this.svg.replaceChildren();
    for (const name of ["unseen", "sequence", "path", "poses", "dirt", "markers", "rooms", "goal", "robot"]) {
      this.layers[name] = svgEl("g", { class: `layer-${name}` }, this.svg);
    }
    this.pathEl = svgEl("polyline", { class: "robot-path", points: "" }, this.layers.path);
    this.unseenEl = svgEl("path", { class: "unseen", "data-testid": "unseen", d: "" }, this.layers.unseen);
    this.unseenKey = null;
    this.setPath(this.path);
  }

  // The floor of the room being inspected that the camera has not seen (status.unseen: runs of
  // scale × scale cells along rows, image order), one path; redrawn only when it changed.
  setUnseen(u) {
    const key = u ? `${u.room}:${u.unseen_cells}:${u.scale}:${u.runs.length}` : "";
    if (key === this.unseenKey || !this.unseenEl) return;
    this.unseenKey = key;
    const parts = [];
    if (u) {
      const k = u.scale;
      for (const [row, col, len] of u.runs) parts.push(`M${col * k},${row * k}h${len * k}v${k}h${-len * k}z`);
    }
    this.unseenEl.setAttribute("d", parts.join(""));
    this.unseenEl.setAttribute("data-room", u ? u.room : "");
    this.unseenEl.setAttribute("data-unseen-cells", u ? u.unseen_cells : 0);
    this.unseenEl.setAttribute("data-floor-cells", u ? u.floor_cells : 0);
    const title = this.unseenEl.querySelector("title") || svgEl("title", {}, this.unseenEl);
    title.textContent = u
      ? `room ${u.room}: ${u.unseen_cells} of ${u.floor_cells} floor cells not seen yet`
      : "";
  }

  // Size of a marker, in cells, so that it is `px` screen pixels tall whatever the map size.
  px(px) {
    const shown = this.svg.getBoundingClientRect().width || 800;
    return (px * this.width) / shown;
  }

  // Paints grid and rooms into the canvas (only when room statuses changed).
  paint(rooms) {
    if (!this.width) return;
    const byId = new Map(rooms.map((r) => [r.id, r.status]));
    const signature = rooms.map((r) => `${r.id}:${r.status}`).join(",");
    if (signature === this.roomStatus) return;
    this.roomStatus = signature;
    const ctx = this.canvas.getContext("2d");
    const img = ctx.createImageData(this.width, this.height);
    const px = img.data;
    const colours = new Map();
    const n = this.width * this.height;
    for (let i = 0; i < n; i++) {
      const code = this.grid ? this.grid[i] : 0;
      const label = this.labels ? this.labels[i] : 0;
      let rgb;
      if (code === 1) rgb = [52, 58, 70];
      else if (code === 2 && !label) rgb = [226, 229, 234];
      else if (label) {
        rgb = colours.get(label);
        if (!rgb) {
          rgb = roomRgb(label, byId.get(label));
          colours.set(label, rgb);
        }
        if (byId.get(label) === "unreachable" && ((i % this.width) + Math.floor(i / this.width)) % 8 < 2) {
          rgb = [160, 160, 160];
        }
      } else rgb = this.grid ? [250, 250, 250] : [226, 229, 234];
      const o = i * 4;
      px[o] = rgb[0]; px[o + 1] = rgb[1]; px[o + 2] = rgb[2]; px[o + 3] = 255;
    }
    ctx.putImageData(img, 0, 0);
  }

  // Replaces or extends the robot path.
  setPath(points) {
    this.path = points;
    if (!this.toImage || !this.pathEl) return;
    this.pathD = points.map(([x, y]) => this.toImage(x, y).map((v) => v.toFixed(1)).join(",")).join(" ");
    this.pathEl.setAttribute("points", this.pathD);
  }

  extendPath(start, points) {
    if (start < this.path.length) this.path.length = start;
    if (start > this.path.length) return; // a gap: wait for a full path
    if (start < this.path.length || !this.pathEl || !this.toImage) {
      this.setPath(this.path.concat(points));
      return;
    }
    for (const p of points) this.path.push(p);
    const more = points.map(([x, y]) => this.toImage(x, y).map((v) => v.toFixed(1)).join(",")).join(" ");
    this.pathD = this.pathD ? `${this.pathD} ${more}` : more;
    this.pathEl.setAttribute("points", this.pathD);
  }

  // Redraws everything that moves.
  render(s) {
    if (!this.toImage) return;
    this.paint(s.rooms);
    this.setUnseen(s.unseen || null);
    const T = this.toImage;
    const L = this.layers;
    const r = this.px(1);
    this.pathEl.setAttribute("stroke-width", (2.2 * r).toFixed(2));

    // Room sequence and labels.
    L.sequence.replaceChildren();
    L.rooms.replaceChildren();
    const ordered = s.rooms.filter((room) => room.order !== null && Number.isFinite(room.centre[0]))
      .sort((a, b) => a.order - b.order);
    if (ordered.length > 1) {
      svgEl("polyline", {
        class: "room-sequence",
        points: ordered.map((room) => T(room.centre[0], room.centre[1]).join(",")).join(" "),
        "stroke-width": (1.5 * r).toFixed(2),
        "stroke-dasharray": `${(6 * r).toFixed(1)} ${(5 * r).toFixed(1)}`,
      }, L.sequence);
    }
    for (const room of s.rooms) {
      if (!Number.isFinite(room.centre[0])) continue;
      const [cx, cy] = T(room.centre[0], room.centre[1]);
      const g = svgEl("g", {
        "data-testid": "room",
        "data-room-id": room.id,
        "data-status": room.status,
        class: `room room-${room.status}${s.current_room === room.id ? " room-current" : ""}`,
        transform: `translate(${cx.toFixed(1)},${cy.toFixed(1)})`,
      }, L.rooms);
      const ring = s.current_room === room.id ? 3.5 : 2;
      svgEl("circle", { r: (11 * r).toFixed(2), fill: roomCss(room.id), "stroke-width": (ring * r).toFixed(2) }, g);
      const t = svgEl("text", { "font-size": (11 * r).toFixed(2), dy: (4 * r).toFixed(2) }, g);
      t.textContent = room.id;
      if (room.order !== null) {
        const o = svgEl("text", {
          class: "room-order", "font-size": (9 * r).toFixed(2),
          x: (13 * r).toFixed(2), y: (-9 * r).toFixed(2),
        }, g);
        o.textContent = `#${room.order + 1}`;
      }
      const title = svgEl("title", {}, g);
      title.textContent = `room ${room.id}: ${room.status}${room.planned_unreachable ? " (no path when planned)" : ""}, ` +
        `${room.area_m2.toFixed(1)} m², ${room.poses.filter((p) => p.status === "reached").length}/${room.poses.length} poses`;
    }

    // Inspection poses.
    L.poses.replaceChildren();
    for (const room of s.rooms) {
      for (const p of room.poses) {
        const [x, y] = T(p.pose.x, p.pose.y);
        const cls = `pose pose-${p.status}`;
        if (p.status.startsWith("skipped")) {
          const d = 4 * r;
          svgEl("path", {
            class: cls, d: `M${x - d},${y - d}L${x + d},${y + d}M${x - d},${y + d}L${x + d},${y - d}`,
            "stroke-width": (2.2 * r).toFixed(2),
          }, L.poses);
        } else {
          svgEl("circle", { class: cls, cx: x.toFixed(1), cy: y.toFixed(1), r: (3 * r).toFixed(2), "stroke-width": (1.2 * r).toFixed(2) }, L.poses);
        }
      }
    }

    // Dirt spots.
    L.dirt.replaceChildren();
    for (const d of s.dirt) {
      const [x, y] = T(d.x, d.y);
      const k = 5 * r;
      const el = svgEl("path", {
        class: `dirt dirt-${d.status}`,
        "data-testid": "dirt",
        "data-status": d.status,
        d: `M${x},${y - k}L${x + k},${y}L${x},${y + k}L${x - k},${y}Z`,
        "stroke-width": (1.2 * r).toFixed(2),
      }, L.dirt);
      const title = svgEl("title", {}, el);
      title.textContent = `${d.id ? `dirt ${d.id}` : "dirt (numbered when detection stops)"}: ${d.status}`;
    }

    // Markers.
    L.markers.replaceChildren();
    for (const m of s.markers) {
      const [x, y] = T(m.pose.x, m.pose.y);
      const k = 4 * r;
      const el = svgEl("rect", { class: "marker", x: x - k, y: y - k, width: 2 * k, height: 2 * k, "stroke-width": r }, L.markers);
      svgEl("title", {}, el).textContent = `marker ${m.label}`;
    }

    // Goal.
    L.goal.replaceChildren();
    if (s.goal) {
      const [gx, gy] = T(s.goal.pose.x, s.goal.pose.y);
      if (s.robot) {
        const [rx, ry] = T(s.robot.x, s.robot.y);
        svgEl("line", {
          class: "goal-line", x1: rx, y1: ry, x2: gx, y2: gy, "stroke-width": (1.2 * r).toFixed(2),
          "stroke-dasharray": `${(3 * r).toFixed(1)} ${(3 * r).toFixed(1)}`,
        }, L.goal);
      }
      const g = svgEl("g", { class: "goal", transform: `translate(${gx},${gy})` }, L.goal);
      svgEl("circle", { r: 7 * r, "stroke-width": 1.8 * r }, g);
      svgEl("path", { d: `M${-10 * r},0H${10 * r}M0,${-10 * r}V${10 * r}`, "stroke-width": 1.2 * r }, g);
      svgEl("title", {}, g).textContent = `goal: ${s.goal.purpose.replace(/_/g, " ")}`;
    }

    // Robot.
    L.robot.replaceChildren();
    if (s.robot) {
      const [x, y] = T(s.robot.x, s.robot.y);
      const deg = (-s.robot.yaw * 180) / Math.PI;
      const g = svgEl("g", { class: "robot", transform: `translate(${x},${y}) rotate(${deg.toFixed(1)})` }, L.robot);
      const k = 8 * r;
      svgEl("circle", { r: k, "stroke-width": 1.5 * r }, g);
      svgEl("path", { d: `M${k * 1.5},0L${-k * 0.4},${-k * 0.7}L${-k * 0.4},${k * 0.7}Z` }, g);
    }
  }
}

window.MapView = MapView;
window.roomCss = roomCss;
