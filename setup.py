"""Optional C accelerator for the physics step; the pure-Python step is the reference.

The extension is optional: if it cannot be compiled the package still installs and the
pure-Python integrator is used (sitl_plant.physics.dynamics reports which one is active).
"""
from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "sitl_plant.physics._fastdyn",
            sources=["sitl_plant/physics/_fastdyn.c"],
            optional=True,
            extra_compile_args=["-O2"],
        )
    ]
    if __import__("os").path.exists("sitl_plant/physics/_fastdyn.c")
    else [],
)
