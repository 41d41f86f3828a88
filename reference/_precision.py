"""float64 is required by the reference; it checks, never sets, the global flag (STYLE §6)."""

import jax.numpy as jnp


def require_x64() -> None:
    """Check that JAX runs in float64, which the reference needs; it checks, never sets, the flag.

    **Raises:**

    - `RuntimeError` (saying how to enable it: JAX_ENABLE_X64=1, or
      jax.config.update('jax_enable_x64', True) before creating any array) when the default
      float dtype is not float64.
    """
    if jnp.zeros(()).dtype != jnp.float64:
        raise RuntimeError(
            "reference/ needs float64: set JAX_ENABLE_X64=1, or call "
            "jax.config.update('jax_enable_x64', True) before creating any array."
        )
