"""The velocity-level admittance controller (mink IK) for velocity-commanded arms.

``controller`` (the tick pipeline), ``stages`` (pre-contact, approach, timeout), ``tip_motion``
(the wanted tip velocity), ``tip_command`` (its bounds and mink's targets), ``ik`` (the mink
problem), ``law`` (gains and the normal admittance law), ``limits`` (Cartesian limits),
``safe_output`` (joint clip and safe retreat), ``force_sensor`` (tare and plausibility),
``flags`` (tracking flags), ``info`` (the fixed ``info`` keys), ``inputs`` (argument checks).
"""

from kdtransfer.control.admittance.controller import AdmittanceController

__all__ = ["AdmittanceController"]
