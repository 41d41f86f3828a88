import os

import jax

jax.config.update("jax_enable_x64", True)  # before anything creates an array
import hypothesis

# deadline=None: the first call of each shape compiles. derandomize: CI is reproducible.
hypothesis.settings.register_profile(
    "ci", derandomize=True, deadline=None, max_examples=12, print_blob=True
)
hypothesis.settings.register_profile("stress", deadline=None, max_examples=10_000)
hypothesis.settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
