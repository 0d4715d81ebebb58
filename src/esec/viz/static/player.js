// esec scene player: draws one recording's boxes with three.js at any time t.
// Shared by the viewer page and the study app. Defines window.EsecPlayer.
(function () {
  "use strict";

  const UP = {
    "+x": [1, 0, 0], "-x": [-1, 0, 0], "+y": [0, 1, 0],
    "-y": [0, -1, 0], "+z": [0, 0, 1], "-z": [0, 0, -1],
  };

  // Last frame index whose time is <= t (binary search; times increase).
  function frameAt(times, t) {
    let lo = 0, hi = times.length - 1;
    if (t <= times[0]) return 0;
    if (t >= times[hi]) return hi;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (times[mid] <= t) lo = mid; else hi = mid - 1;
    }
    return lo;
  }

  function create(THREE, container, scene, options) {
    const opts = options || {};
    const width = container.clientWidth || 640;
    const height = container.clientHeight || 420;
    // preserveDrawingBuffer: the pixels stay readable after a frame (tests, screenshots).
    const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    renderer.setPixelRatio(1);
    renderer.setSize(width, height);
    container.appendChild(renderer.domElement);

    const s3 = new THREE.Scene();
    s3.background = new THREE.Color(opts.background || "#eef0f2");
    const camera = new THREE.PerspectiveCamera(40, width / height, 0.01, 200);
    s3.add(new THREE.AmbientLight(0xffffff, 1.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(2, 5, 3);
    s3.add(sun);

    const world = new THREE.Group();
    const up = UP[scene.up] || UP["+z"];
    world.quaternion.setFromUnitVectors(new THREE.Vector3(up[0], up[1], up[2]),
                                        new THREE.Vector3(0, 1, 0));
    s3.add(world);

    const unit = new THREE.BoxGeometry(1, 1, 1);
    const edges = new THREE.EdgesGeometry(unit);
    const meshes = scene.objects.map(function (o) {
      const ground = o.role === "ground";
      const mat = new THREE.MeshLambertMaterial({
        color: o.color, transparent: ground, opacity: ground ? 0.45 : 1.0,
      });
      const mesh = new THREE.Mesh(unit, mat);
      const line = new THREE.LineSegments(edges, new THREE.LineBasicMaterial({
        color: o.role === "hand" ? 0x000000 : 0x555555,
      }));
      mesh.add(line);
      mesh.visible = false;
      world.add(mesh);
      return mesh;
    });

    // Labels: the hand, the ground and the fundamental objects carry their role tag.
    const overlay = document.createElement("div");
    overlay.className = "esec-labels";
    container.appendChild(overlay);
    const labels = scene.objects.map(function (o) {
      if (!opts.labels || !o.tag) return null;
      const el = document.createElement("span");
      el.className = "esec-label esec-role-" + (o.role || "object");
      el.textContent = o.tag === "H" ? "Hand" : (o.tag === "G" ? "Ground" : o.tag + " · " + o.id);
      overlay.appendChild(el);
      return el;
    });

    // Frame the camera on everything but the ground, over the whole recording.
    const box = new THREE.Box3();
    const tmp = new THREE.Vector3();
    scene.tracks.forEach(function (track, i) {
      if (scene.objects[i].role === "ground") return;
      track.forEach(function (v) {
        if (!v) return;
        for (const s of [-0.5, 0.5]) {
          tmp.set(v[0] + s * v[3], v[1] + s * v[4], v[2] + s * v[5]).applyQuaternion(world.quaternion);
          box.expandByPoint(tmp);
        }
      });
    });
    if (box.isEmpty()) box.set(new THREE.Vector3(-1, -1, -1), new THREE.Vector3(1, 1, 1));
    const centre = box.getCenter(new THREE.Vector3());
    const radius = Math.max(0.15, box.getSize(new THREE.Vector3()).length() / 2);
    const dist = 1.05 * radius / Math.tan((camera.fov * Math.PI / 180) / 2);
    const dir = new THREE.Vector3(0.55, 0.6, 1.0).normalize();
    camera.position.copy(centre).addScaledVector(dir, dist);
    camera.lookAt(centre);

    let hidden = false;
    let current = 0;

    function placeLabels() {
      const w = renderer.domElement.clientWidth, h = renderer.domElement.clientHeight;
      meshes.forEach(function (mesh, i) {
        const el = labels[i];
        if (!el) return;
        if (!mesh.visible) { el.style.display = "none"; return; }
        mesh.getWorldPosition(tmp);
        tmp.project(camera);
        el.style.display = "";
        el.style.left = ((tmp.x + 1) / 2 * w).toFixed(1) + "px";
        el.style.top = ((1 - tmp.y) / 2 * h).toFixed(1) + "px";
      });
    }

    function render() {
      renderer.render(s3, camera);
      placeLabels();
    }

    function setTime(t) {
      current = t;
      const f = frameAt(scene.times, t);
      meshes.forEach(function (mesh, i) {
        const v = scene.tracks[i][f];
        if (hidden || !v) { mesh.visible = false; return; }
        mesh.visible = true;
        mesh.position.set(v[0], v[1], v[2]);
        mesh.scale.set(v[3], v[4], v[5]);
        mesh.quaternion.set(v[7], v[8], v[9], v[6]);
      });
      render();
      return f;
    }

    // The study's key press: every object vanishes (thesis ch. 5, test stage).
    function hideAll() { hidden = true; setTime(current); }
    function showAll() { hidden = false; setTime(current); }

    function dispose() {
      renderer.dispose();
      container.removeChild(renderer.domElement);
      container.removeChild(overlay);
    }

    setTime(0);
    return {
      setTime: setTime, hideAll: hideAll, showAll: showAll, dispose: dispose,
      duration: scene.duration, canvas: renderer.domElement,
      visibleCount: function () { return meshes.filter(function (m) { return m.visible; }).length; },
    };
  }

  // three.js from text inlined in the page: the module build imports './three.core.js',
  // which a data: URL module cannot resolve, so the core goes in as a data: URL too.
  function loadInlineThree(coreId, moduleId) {
    const enc = function (s) { return "data:text/javascript;charset=utf-8," + encodeURIComponent(s); };
    const coreUrl = enc(document.getElementById(coreId).textContent);
    const mod = document.getElementById(moduleId).textContent
      .split("'./three.core.js'").join(JSON.stringify(coreUrl));
    return import(enc(mod));
  }

  window.EsecPlayer = { create: create, frameAt: frameAt, loadInlineThree: loadInlineThree };
})();
