"""Verification: stiff and extreme cases in both modes, each against a closed form or an
invariant (``taichi-gcm stability``, docs/stability.md); ``cases`` is their index."""
