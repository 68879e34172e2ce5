"""The velocity-level admittance controller (mink IK) for velocity-commanded arms."""

from kdtransfer.control.admittance.controller import AdmittanceController

__all__ = ["AdmittanceController"]
