"""Python-side homes of what the add-on computes (not bpy data): the motion graphs, the
action recognisers and the Augment section's candidate searches of the scenes.

A scene's settings hold a key (a fresh one per result) into a store, so undo brings back the
key, and with it the result, from before. After reopening a .blend the stores are empty: a
graph or recogniser then comes from the file the scene's settings name (read when needed,
cached by path, modification time and size); a search must be run again.
"""

import os
import uuid
from collections import OrderedDict

import bpy
from bpy.app.handlers import persistent

from . import handlers, native


def _file_id(path):
    st = os.stat(path)
    return (path, st.st_mtime_ns, st.st_size)


class Memory:
    """Results under fresh keys; the ``limit`` most recently used stay."""

    def __init__(self, limit):
        self.limit = limit
        self._items = OrderedDict()  # key -> result

    def put(self, result):
        """Keep ``result``; returns its new key."""
        key = uuid.uuid4().hex
        self._items[key] = result
        while len(self._items) > self.limit:
            self._items.popitem(last=False)
        return key

    def get(self, key, touch=False):
        """The result under ``key`` (None when it is gone); ``touch`` marks it used."""
        result = self._items.get(key) if key else None
        if result is not None and touch:
            self._items.move_to_end(key)
        return result

    def __getitem__(self, key):
        return self._items[key]

    def clear(self):
        self._items.clear()


class SceneStore:
    """Results kept in memory under keys held by a scene's settings, backed by files.

    ``settings``: the scene's property group attribute; ``key_prop`` and ``path_prop``: its
    key and file path properties; ``load(path)`` reads a file; the ``limit`` most recently
    used results stay in memory (a scene's file brings one back)."""

    def __init__(self, settings, key_prop, path_prop, load, limit):
        self.settings, self.key_prop, self.path_prop = settings, key_prop, path_prop
        self.load = load
        self._memory = Memory(limit)
        self._files = {}  # (absolute path, mtime, size) -> result

    def _settings(self, scene):
        return getattr(scene, self.settings)

    def file(self, scene):
        """Absolute path of the scene's file, or '' when none is set."""
        path = getattr(self._settings(scene), self.path_prop)
        return os.path.abspath(bpy.path.abspath(path)) if path else ""

    def put(self, result):
        """Keep ``result`` in memory; returns its new key."""
        return self._memory.put(result)

    def in_memory(self, scene):
        """The scene's result if it is in memory (never reads a file), else None."""
        result = self._memory.get(getattr(self._settings(scene), self.key_prop))
        if result is None:
            path = self.file(scene)
            if path and os.path.isfile(path):
                result = self._files.get(_file_id(path))
        return result

    def available(self, scene):
        """True when the scene has a result in memory or a file to read it from (cheap)."""
        if self.in_memory(scene) is not None:
            return True
        path = self.file(scene)
        return bool(path) and os.path.isfile(path)

    def get(self, scene):
        """The scene's result: in memory, else read from its file; None when it has none.
        Raises when the file cannot be read."""
        result = self.in_memory(scene)
        if result is not None:
            self._memory.get(getattr(self._settings(scene), self.key_prop), touch=True)
            return result
        path = self.file(scene)
        if not path or not os.path.isfile(path):
            return None
        return self.load_file(path)

    def load_file(self, path):
        """Read a file (cached by path, modification time and size)."""
        fid = _file_id(path)
        result = self._files.get(fid)
        if result is None:
            result = self.load(path)
            for old in [k for k in self._files if k[0] == path]:
                del self._files[old]
            self._files[fid] = result
        return result

    def clear(self):
        """Forget every result."""
        self._memory.clear()
        self._files.clear()


#: The scenes' motion graphs (``augmg.MotionGraph``).
graphs = SceneStore(
    "augmg_graph", "graph_key", "graph_path", lambda p: native.augmg().MotionGraph.load(p), 16
)
#: The scenes' action recognisers (``augmg.ActionRecognizer``).
recognisers = SceneStore(
    "augmg_video", "model_key", "model_path", lambda p: native.augmg().ActionRecognizer.load(p), 8
)


#: The Augment section's candidate searches (``augment.jobs.CandidateSet``), by the key in
#: ``scene.augmg_augment.candidates_key``: the scenes' latest ones, and earlier ones undo can
#: bring back.
searches = Memory(16)


def clear():
    """Forget every result (unregistering, or another file opening)."""
    graphs.clear()
    recognisers.clear()
    searches.clear()


@persistent
def on_load_pre(*_args):
    """``bpy.app.handlers.load_pre``: another file replaces this one's scenes."""
    clear()


def register():
    handlers.add_load_pre(on_load_pre)


def unregister():
    handlers.remove_load_pre(on_load_pre)
    clear()
