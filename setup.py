"""Optional C accelerators for the physics step and the onboard control tick; the pure-Python
code is the reference.

The extensions are optional: if one cannot be compiled the package still installs and the
pure-Python code is used (sitl_plant.physics.dynamics.BACKEND and
sitl_plant.firmware.control.cascade.BACKEND report which one is active).
"""
from setuptools import Extension, setup

_EXTENSIONS = (("sitl_plant.physics._fastdyn", "sitl_plant/physics/_fastdyn.c"),
               ("sitl_plant.firmware.control._fastctl", "sitl_plant/firmware/control/_fastctl.c"))

setup(
    ext_modules=[
        Extension(name, sources=[src], depends=["sitl_plant/_accel.h"], optional=True,
                  extra_compile_args=["-O2"])
        for name, src in _EXTENSIONS
        if __import__("os").path.exists(src)
    ],
)
