"""Session files on disk (folder of CSVs + manifest, or one .npz) and stream alignment.

- :func:`save_session` / :func:`load_session` — the documented session format (see
  :mod:`kdtransfer.io.format` and docs/session_format.md); loading validates every stream and
  raises ``SessionFormatError`` naming file, column and row.
- :func:`align_session` — every stream of every trial on a common clock, trials concatenated
  (the paper's M 16 × 939, F_h, p), as an :class:`AlignedSession`.
- :func:`load_xdf` — a LabRecorder ``.xdf`` recording (EMG, fingertip, mat, trial markers) as
  a session (pyxdf, the ``xdf`` extra).
"""

from kdtransfer.io.alignment import AlignedSession, FingertipFilter, align_session
from kdtransfer.io.format import FORMAT_NAME, FORMAT_VERSION, mat_columns
from kdtransfer.io.session_files import load_session, save_session, sessions_equal
from kdtransfer.io.xdf import XdfFormatError, load_xdf

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "AlignedSession",
    "FingertipFilter",
    "XdfFormatError",
    "align_session",
    "load_session",
    "load_xdf",
    "mat_columns",
    "save_session",
    "sessions_equal",
]
