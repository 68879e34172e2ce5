"""What the hybrid and admittance controllers share: the contact laws, their settings, the input
checks, the setpoint clock, the tick monitor, the start posture and the kernel compiler."""
