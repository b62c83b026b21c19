"""ament_python package: `colcon build` in a full ROS install, or `pip install -e .` (see Makefile)."""

from glob import glob

from setuptools import find_packages, setup

package_name = "origami_ros"


def shipped(folder: str, pattern: str) -> tuple[str, list[str]]:
    """A data_files entry: ``folder/pattern`` installed to ``share/origami_ros/folder``, where
    origami_ros.resources finds it (ament index under colcon, the wheel's RECORD under pip).
    Paths are relative to the package folder, the working directory of pip, colcon and build; an
    empty match (run from elsewhere) stops the build instead of installing a package without data."""
    files = sorted(glob(f"{folder}/{pattern}"))
    if not files:
        raise SystemExit(f"setup.py: no {folder}/{pattern} here: run it from the package folder")
    return f"share/{package_name}/{folder}", files


setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*", "bench"]),
    # three.js travels with the editor when make gui-js installed it (web/package.json pins it)
    package_data={"origami_ros.gui": ["static/*", "web/package.json", "web/package-lock.json",
                                      "web/node_modules/three/LICENSE", "web/node_modules/three/build/three.module.js",
                                      "web/node_modules/three/build/three.core.js",
                                      "web/node_modules/three/examples/jsm/controls/OrbitControls.js"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        shipped("patterns", "*.yaml"),
        shipped("config", "*.yaml"),
        shipped("launch", "*.launch.py"),
    ],
    # Pure-Python runtime dependencies; versions are pinned in requirements.txt. rclpy and the
    # message packages are deliberately absent: in a ROS install they come from the system
    # (package.xml), and pip must never install them over it.
    install_requires=["numpy", "PyYAML", "triangle", "mujoco", "numba", "llvmlite", "scipy", "cma", "matplotlib",
                      "imageio", "pillow", "tqdm", "gymnasium", "rosbags", "opencv-python-headless"],
    extras_require={"hardware": ["dynamixel-sdk", "pyserial"]},
    zip_safe=True,
    maintainer="origami_ros developers",
    maintainer_email="origami-ros@users.noreply.github.com",
    description="Origami crease patterns as MuJoCo flex mechanisms, driven and optimized over ROS 2.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "origami = origami_ros.cli:main",
            "sim_node = origami_ros.nodes.sim_node:main",
            "dynamixel_node = origami_ros.nodes.dynamixel_node:main",
            "optimizer_node = origami_ros.nodes.optimizer_node:main",
        ],
    },
)
