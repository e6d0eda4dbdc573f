"""The standalone page: meshcat's ``static_html()`` plus a small script that makes it drivable.

meshcat replays each recorded command through ``fetch("data:...")``, which finishes in no
guaranteed order and after the page's scripts; the page here decodes them in order instead.
The script adds ``window.inchworm``: ``ready`` (a promise: every object and texture is
loaded and drawn), ``seek(state)`` (pause the animation there), ``frame()`` (the state on
show) and keeps the page title on the current step. ``page.html#t=5`` opens at state 5,
``#t=end`` at the last one.
"""

from __future__ import annotations

import html as html_escape
import json
import re

from inchworm.viewer.scene import Scene

_COMMAND = re.compile(
    r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)\s*'
    r"\.then\(res => res\.arrayBuffer\(\)\)\s*"
    r"\.then\(buffer => viewer\.handle_command_bytearray\(new Uint8Array\(buffer\)\)\);"
)
_VIEWER = 'var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));'

_HOOKS = """
var inchwormPending = 0;
function inchwormBytes(text) {
    var raw = atob(text), bytes = new Uint8Array(raw.length);
    for (var i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    return bytes;
}
(function () {
    var fromJson = viewer.set_object_from_json.bind(viewer), setObject = viewer.set_object.bind(viewer);
    viewer.set_object_from_json = function (path, json) { inchwormPending += 1; fromJson(path, json); };
    viewer.set_object = function (path, object) { setObject(path, object); inchwormPending -= 1; };
})();
"""

_API = """
<script>
(function () {
    var meta = %s, animator = viewer.animator;
    function painted() {
        return new Promise(function (done) { requestAnimationFrame(function () { requestAnimationFrame(done); }); });
    }
    function frame() {
        return Math.max(0, Math.min(meta.steps, Math.floor(animator.time + 1e-6)));
    }
    function seek(state) {
        var time = state === "end" ? meta.steps : Math.max(0, Math.min(meta.steps, Number(state)));
        animator.pause();
        animator.seek(time);
        animator.display_progress(time);
        viewer.set_dirty();
        return painted().then(function () { return frame(); });
    }
    function settle() {
        return painted().then(function () { return inchwormPending > 0 ? settle() : painted(); });
    }
    var start = new URLSearchParams(location.hash.slice(1)).get("t");
    var shown = -1;
    (function title() {
        var now = frame();
        if (now !== shown) { shown = now; document.title = meta.titles[now]; }
        requestAnimationFrame(title);
    })();
    window.inchworm = {
        steps: meta.steps, titles: meta.titles, seek: seek, frame: frame,
        pending: function () { return inchwormPending; },
        ready: settle().then(function () { return start === null ? frame() : seek(start); })
    };
})();
</script>
"""


def standalone(page: str, scene: Scene) -> str:
    """The page meshcat's ``static_html()`` returned, made ordered, titled and drivable."""
    if _VIEWER not in page:
        raise ValueError("unexpected meshcat page: the viewer construction was not found")
    body = page.replace(_VIEWER, _VIEWER + _HOOKS, 1)
    body = _COMMAND.sub(lambda m: f'viewer.handle_command_bytearray(inchwormBytes("{m[1]}"));', body)
    if "fetch(\"data:application/octet-binary" in body:
        raise ValueError("unexpected meshcat page: some commands were not recognised")
    meta = json.dumps({"steps": scene.steps, "titles": list(scene.titles)}).replace("</", "<\\/")
    head, end, tail = body.rpartition("</body>")
    body = head + _API % meta + end + tail
    title = html_escape.escape(scene.titles[-1] if scene.titles else "inchworm")
    return body.replace("<title>MeshCat</title>", f"<title>{title}</title>", 1)
