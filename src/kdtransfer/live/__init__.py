"""Live mode over the Lab Streaming Layer: EMG (and fingertip) streams in, F̂ out.

pylsl is imported lazily (``live.lsl.load_pylsl``), so ``import kdtransfer`` works without it;
using live mode without it raises :class:`LiveUnavailableError` with the install command.
:class:`LiveChecks` (re-donning check, then drift monitor) runs on plain arrays.
"""

from kdtransfer.live.checks import LiveChecks, LiveWarning
from kdtransfer.live.lsl import LiveUnavailableError, StreamNotFoundError, load_pylsl
from kdtransfer.live.session import LiveConfig, LiveReport, LiveTransfer

__all__ = [
    "LiveChecks",
    "LiveConfig",
    "LiveReport",
    "LiveTransfer",
    "LiveUnavailableError",
    "LiveWarning",
    "StreamNotFoundError",
    "load_pylsl",
]
