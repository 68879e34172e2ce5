"""What the hybrid and admittance controllers share: the contact laws (CasADi expressions, and
their compiled function for Python callers) and their settings, the force tare, the margins
from the limits, the input checks, the setpoint clock, the tick monitor, the start posture,
the kernel compiler and the zero-copy function binding."""
