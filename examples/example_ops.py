"""What the example scripts share: calling the add-on's operators from a script."""

from __future__ import annotations


def run(op, **kwargs) -> None:
    """Call an operator; exit with its message when it fails."""
    try:
        result = op(**kwargs)
    except RuntimeError as err:
        raise SystemExit(f"{op.idname_py()} failed: {err}") from None
    if result != {"FINISHED"}:
        raise SystemExit(f"{op.idname_py()} returned {result}")
