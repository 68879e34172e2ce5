"""The Drake engine of ``kd.sim.simulate(..., engine="drake")`` (optional extra ``drake``).

:class:`DrakeEngine` runs the same :class:`~kdtransfer.sim.Scenario` on a discrete Drake
``MultibodyPlant`` built from the generated MJCF, with point or hydroelastic contact
(:class:`DrakeContact`). pydrake is imported when an engine is built, not with this package.
"""

from kdtransfer.sim.drake.contact import APPROXIMATIONS, CONTACT_MODELS, DrakeContact
from kdtransfer.sim.drake.engine import DrakeEngine, check_scenario

__all__ = ["APPROXIMATIONS", "CONTACT_MODELS", "DrakeContact", "DrakeEngine", "check_scenario"]
