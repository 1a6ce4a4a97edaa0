"""Compiled dynamics: integrator core, n-body and CR3BP right-hand sides."""
