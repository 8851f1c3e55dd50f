"""Background jobs of the sidebar's sections and the operators that run them.

A job reads Blender data when it is made (on the main thread), works in a thread (``start``)
or now (``run``) without touching bpy data, and applies its result to the scene on the main
thread (:func:`apply`). Only a finished, uncancelled job changes the scene. Each section runs
at most one job per scene at a time (:func:`running`). Modal timers need a window, so in
background mode and from scripts the operators run their job synchronously (docs/docs/DESIGN.md §5).
"""

import threading
import time

import bpy
from bpy.app.handlers import persistent

from . import handlers, native

_running = {}  # (section, scene session_uid) -> Job


def fail(op, err):
    """Report ``err`` as the operator's error; the operator's result."""
    op.report({"ERROR"}, str(err) or type(err).__name__)
    return {"CANCELLED"}


def done(op, message):
    """Report ``message`` as what the operator did; the operator's result."""
    op.report({"INFO"}, message)
    return {"FINISHED"}


def tag_redraw(context):
    """Redraw the areas showing a section's progress."""
    screen = getattr(context, "screen", None)
    for area in screen.areas if screen is not None else ():
        if area.type in ("VIEW_3D", "CLIP_EDITOR"):
            area.tag_redraw()


class Job:
    """Work on data read from Blender, in a background thread (``start``) or now (``run``).

    Subclasses set ``section`` (whose job it is), ``what`` (its name in reports) and
    ``title`` (the progress bar's text), and define ``work()`` (no bpy data; may call
    :meth:`check` between steps) and ``finish(op, scene)`` (the main thread's part: apply the
    result, return the operator's result). Afterwards ``error`` holds what the work raised.
    ``cancelled`` is the Progress's: a cancel at any time before ``finish`` drops the result."""

    section = ""
    what = "Job"
    title = "Working"
    #: The work cannot stop part way: cancelling gives the scene back at once and the
    #: thread's result is dropped when it ends.
    quits_at_once = False

    def __init__(self):
        self.progress = native.augmg().Progress()
        self.error = None
        self.seconds = 0.0
        self._t0 = None
        self._ran = False
        self._thread = None

    def check(self):
        """Raise ``augmg.Cancelled`` once the job is cancelled."""
        if self.progress.cancelled:
            raise native.augmg().Cancelled("cancelled")

    def run(self):
        """Work in the calling thread."""
        augmg = native.augmg()
        self._t0 = time.perf_counter()
        try:
            self.check()
            self.work()
            self.check()
        except augmg.Cancelled:
            pass  # nothing to apply: the scene stays as it was
        except Exception as err:  # the native ValueErrors, decoding and file errors
            self.error = err
        self.seconds = time.perf_counter() - self._t0
        self._ran = True

    def start(self):
        """Work in a background thread (the native calls release the GIL)."""
        self._t0 = time.perf_counter()
        self._thread = threading.Thread(
            target=self.run, name=f"augmg-{self.section or 'job'}", daemon=True
        )
        self._thread.start()

    @property
    def done(self):
        return self._thread is None or not self._thread.is_alive()

    @property
    def cancelled(self):
        return bool(self.progress.cancelled)

    @property
    def fraction(self):
        return 1.0 if self._ran else float(self.progress.fraction)

    @property
    def elapsed(self):
        """Seconds worked so far (all of them once it ran)."""
        return self.seconds if self._ran else time.perf_counter() - (self._t0 or 0.0)

    def cancel(self):
        """Stop: the job then ends cancelled and changes nothing."""
        self.progress.cancel()

    def join(self, timeout=None):
        if self._thread is not None:
            self._thread.join(timeout)


def apply(op, scene, job):
    """Apply a finished job to ``scene`` (only a success changes it); the operator's result."""
    if job.cancelled:
        op.report({"WARNING"}, f"{job.what} cancelled; nothing changed")
        return {"CANCELLED"}
    if job.error is not None:
        return fail(op, job.error)
    try:
        return job.finish(op, scene)
    except Exception as err:
        return fail(op, err)


# --------------------------------------------------------------------------------------------
# The jobs running per scene


def running(scene, section):
    """The ``section``'s job running for ``scene`` (None when there is none)."""
    return _running.get((section, scene.session_uid))


def add(scene, job):
    """Make ``job`` the one its section runs for ``scene``."""
    _running[(job.section, scene.session_uid)] = job


def remove(job):
    for key in [k for k, j in _running.items() if j is job]:
        del _running[key]


def scene_of(uid):
    """The scene with this ``session_uid`` (None when it is gone)."""
    for scene in bpy.data.scenes:
        if scene.session_uid == uid:
            return scene
    return None


def cancel_all(wait=5.0):
    """Cancel every running job and wait (up to ``wait`` seconds each) for it to stop."""
    jobs = list(_running.values())
    _running.clear()
    for job in jobs:
        job.cancel()
    for job in jobs:
        job.join(wait)


@persistent
def on_load_pre(*_args):
    """``bpy.app.handlers.load_pre``: another file replaces this one's scenes."""
    cancel_all()


def register():
    handlers.add_load_pre(on_load_pre)


def unregister():
    handlers.remove_load_pre(on_load_pre)
    cancel_all()


# --------------------------------------------------------------------------------------------
# Operators


class JobOperator:
    """Mixin of an operator running a :class:`Job`.

    ``execute`` runs the job now; ``invoke`` runs it in a thread while a window-manager timer
    polls it (progress in the section's panel and by the cursor), Esc or the section's Cancel
    button stops it, and the finished job is applied on the main thread. Subclasses set
    ``section`` and ``busy_message`` and define ``prepare(context)``: a new job (not started),
    raising on bad input."""

    bl_options = {"REGISTER", "UNDO"}

    section = ""
    busy_message = "A job is running for this scene"

    _job = None
    _timer = None
    _scene_uid = 0

    @classmethod
    def idle(cls, context):
        """True when the section runs no job for the scene (else says so under the button)."""
        if running(context.scene, cls.section) is not None:
            cls.poll_message_set(cls.busy_message)
            return False
        return True

    @classmethod
    def poll(cls, context):
        return cls.idle(context)

    def execute(self, context):
        try:
            job = self.prepare(context)
        except Exception as err:
            return fail(self, err)
        job.run()
        return apply(self, context.scene, job)

    def invoke(self, context, event):
        if bpy.app.background:  # no modal timers without a window
            return self.execute(context)
        try:
            job = self.prepare(context)
        except Exception as err:
            return fail(self, err)
        self._job = job
        self._scene_uid = context.scene.session_uid
        add(context.scene, job)
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.progress_begin(0, 1)
        wm.modal_handler_add(self)
        job.start()
        tag_redraw(context)
        return {"RUNNING_MODAL"}

    def _end(self, context):
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        remove(self._job)
        tag_redraw(context)

    def modal(self, context, event):
        job = self._job
        if event.type == "ESC" and event.value == "PRESS":
            job.cancel()
        if job.cancelled and job.quits_at_once:
            self._end(context)
            self.report({"WARNING"}, f"{job.what} cancelled; nothing changed")
            return {"CANCELLED"}
        if not job.done:
            if event.type == "TIMER":
                context.window_manager.progress_update(job.fraction)
                tag_redraw(context)
            return {"PASS_THROUGH"}
        self._end(context)
        scene = scene_of(self._scene_uid)
        if scene is None:
            return fail(self, f"the scene was removed before the {job.what.lower()} ended")
        return apply(self, scene, job)

    def cancel(self, context):
        if self._job is not None:
            self._job.cancel()
            self._end(context)


class CancelOperator:
    """Mixin of a section's Cancel button (made by :func:`cancel_operator`): stops the
    section's job running for the scene. Subclasses set ``section``."""

    bl_options = {"REGISTER"}

    section = ""

    @classmethod
    def poll(cls, context):
        return running(context.scene, cls.section) is not None

    def execute(self, context):
        job = running(context.scene, self.section)
        if job is None:
            return fail(self, "nothing is running for this scene")
        job.cancel()
        return {"FINISHED"}


def cancel_operator(idname, label, section, job):
    """The Cancel button (``idname``, shown as ``label``) of ``section``: an operator class
    named after ``idname`` stopping ``job`` ("the motion graph build") running for the
    scene."""
    stop = f"Stop {job} running for this scene"
    return type(
        "AUGMG_OT_" + idname.split(".", 1)[1],
        (CancelOperator, bpy.types.Operator),
        {
            "__doc__": stop,
            "bl_idname": idname,
            "bl_label": label,
            "bl_description": f"{stop} (nothing changes)",
            "section": section,
        },
    )
