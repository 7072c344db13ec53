"""Controller blocks of Brahmi et al. as FMI 2.0 FMUs, with numpy reference implementations.

The reference classes here are the oracles the C FMUs are tested against, and can be used
directly in notebooks. Every quantity is SI (m, s, rad, N); x forward, z up.
"""

from controller_fmu.angular_momentum import AngularMomentum
from controller_fmu.cart_table import CartTable
from controller_fmu.gait_planner import GaitPlanner
from controller_fmu.mpc import Mpc
from controller_fmu.mpc_constrained import MpcConstrained
from controller_fmu.preview_control import PreviewControl
from controller_fmu.push import Push
from controller_fmu.spec import PREVIEW_LENGTH
from controller_fmu.stabilizer import Stabilizer

__all__ = [
    "AngularMomentum",
    "CartTable",
    "GaitPlanner",
    "Mpc",
    "MpcConstrained",
    "PREVIEW_LENGTH",
    "PreviewControl",
    "Push",
    "Stabilizer",
]
