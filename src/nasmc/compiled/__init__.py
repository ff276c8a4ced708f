"""Layer 0: the compiled fast path of the control step and the integrator.

The plain NumPy code in :mod:`nasmc.control` and :mod:`nasmc.simulation` is the reference; this
package holds the same arithmetic compiled, tested equal to it.
"""
