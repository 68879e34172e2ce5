"""The velocity-level admittance controller (mink IK) for velocity-commanded arms.

``controller`` (the tick pipeline), ``arguments`` (constructor checks), ``inputs`` (the tick's
state and setpoint checks), ``contact_tick`` (tare, sensor check, stage, contact laws, slope
estimate step), ``stages`` (pre-contact, approach, timeout), ``tip_motion`` (the wanted tip
velocity by stage), ``tip_command`` (its bounds and mink's targets), ``ik`` (the mink problem),
``law`` (gains and the normal admittance law), ``limits`` (Cartesian limits), ``safe_output``
(joint clip and safe retreat), ``force_sensor`` (tare and plausibility), ``flags`` (tracking
flags), ``info`` (the fixed ``info`` keys), ``surface_estimate`` (the online slope estimate).
"""

from kdtransfer.control.admittance.controller import AdmittanceController

__all__ = ["AdmittanceController"]
