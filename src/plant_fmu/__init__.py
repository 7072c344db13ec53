"""NaoSagittal, the sagittal NAO plant on pymunk (docs/plant.md): model.py is the entry point.

Importing the package checks the pymunk release first: the plant runs on the one whose engine
munk2d/ vendors, and no other (6.6.0 lacks the batch API; 6.11.1 and 7.0 to 7.3.1 order the
batched body data otherwise), so another one is refused here with a message that says what to
install, instead of an error deep inside the model.
"""

import pymunk as _pymunk

PYMUNK_VERSIONS = ("7.4.0",)
"""The pymunk releases the plant runs on; requirements.txt and pyproject.toml pin them."""

if _pymunk.version not in PYMUNK_VERSIONS:
    raise ImportError(f"NaoSagittal needs pymunk {' or '.join(PYMUNK_VERSIONS)}, this Python has "
                      f"pymunk {_pymunk.version} ({_pymunk.__file__}): pip install "
                      f"pymunk=={PYMUNK_VERSIONS[-1]}")
