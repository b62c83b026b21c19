"""Packaging the way ROS users install: the data found under colcon and pip, package.xml's rosdep keys
against what the code imports, the launch file, the license.

The real colcon build and the real wheel install run in .ci/colcon_check.sh (they need PyPI); here
each install kind is laid out by hand in a temporary prefix, as colcon and pip lay it out.
"""

from __future__ import annotations

import ast
import importlib.util
import os
import runpy
import shutil
import subprocess
import sys
import types
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import setuptools
import yaml

from origami_ros import resources
from origami_ros.designs.registry import DESIGNS, family_for_pattern

REPO = Path(__file__).resolve().parents[1]
PACKAGE = "origami_ros"
PYTHON = f"python{sys.version_info.major}.{sys.version_info.minor}"


def tracked(folder: str) -> list[str]:
    """The files git tracks in ``folder`` (names only), the set every install must ship."""
    out = subprocess.run(["git", "ls-files", folder], cwd=REPO, capture_output=True, text=True, check=True).stdout
    return sorted(Path(line).name for line in out.split())


# --- where the data is found ------------------------------------------------------------------
@pytest.fixture
def installed_copy(tmp_path, monkeypatch):
    """origami_ros imported from an install (no checkout beside it), with no ament index or wheel
    to find yet: the tests below add one."""
    site = tmp_path / "lib" / PYTHON / "site-packages"
    monkeypatch.setattr(resources, "_PACKAGE_ROOT", site / PACKAGE)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    # this copy's own dist-info, found before any other origami_ros installed here; no data files yet
    write_record(site, [f"{PACKAGE}/__init__.py"])
    monkeypatch.syspath_prepend(str(site))
    return tmp_path


def write_record(site: Path, files: list[str]) -> None:
    """A minimal installed distribution of origami_ros in ``site`` whose RECORD lists ``files``."""
    dist_info = site / f"{PACKAGE}-0.1.0.dist-info"
    dist_info.mkdir(parents=True, exist_ok=True)
    (dist_info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {PACKAGE}\nVersion: 0.1.0\n")
    (dist_info / "RECORD").write_text("".join(f"{file},,\n" for file in files))


def lay_share(prefix: Path) -> Path:
    """``prefix/share/origami_ros`` with the real patterns and configs, as colcon and pip install them."""
    share = prefix / "share" / PACKAGE
    for folder in ("patterns", "config", "launch"):
        shutil.copytree(REPO / folder, share / folder)
    shutil.copy(REPO / "package.xml", share / "package.xml")
    return share


def test_a_colcon_install_finds_its_data_through_the_ament_index(installed_copy, monkeypatch):
    prefix = installed_copy / "install" / PACKAGE
    share = lay_share(prefix)
    marker = prefix / "share" / "ament_index" / "resource_index" / "packages" / PACKAGE
    marker.parent.mkdir(parents=True)
    marker.write_text("")
    monkeypatch.setenv("AMENT_PREFIX_PATH", os.pathsep.join([str(installed_copy / "elsewhere"), str(prefix)]))

    assert resources.patterns_dir() == share / "patterns"
    assert resources.config_dir() == share / "config"
    assert resources.launch_dir() == share / "launch"
    assert resources.builtin_patterns() == [Path(n).stem for n in tracked("patterns")]
    assert resources.resolve_pattern("walker") == share / "patterns" / "walker.yaml"
    # the installed catapult.yaml given as a path is still the catapult design family (design.* kept)
    assert family_for_pattern(str(share / "patterns" / "catapult.yaml")) is DESIGNS["catapult"]


def test_a_wheel_install_finds_its_data_through_the_distribution_record(installed_copy):
    """pip puts data_files under the scheme's data path (here a --prefix), which need not be sys.prefix."""
    share = lay_share(installed_copy)
    write_record(installed_copy / "lib" / PYTHON / "site-packages",
                 [f"{PACKAGE}/__init__.py", f"../../../share/{PACKAGE}/package.xml",
                  *(f"../../../share/{PACKAGE}/patterns/{name}" for name in tracked("patterns"))])
    assert resources.patterns_dir() == share / "patterns"
    assert resources.resolve_pattern("gripper") == share / "patterns" / "gripper.yaml"


def test_an_ament_index_without_origami_ros_and_no_wheel_is_one_clear_error(installed_copy, monkeypatch):
    other = installed_copy / "opt" / "ros" / "jazzy"
    (other / "share" / "ament_index" / "resource_index" / "packages").mkdir(parents=True)
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(other))
    with pytest.raises(FileNotFoundError, match=r"the patterns folder of origami_ros is missing .*install/setup"):
        resources.patterns_dir()


def test_a_source_checkout_wins_over_an_installed_copy(tmp_path, monkeypatch):
    """A developer running from the checkout gets the data that goes with the code, even with a
    sourced workspace that has another origami_ros in it."""
    prefix = tmp_path / "install"
    lay_share(prefix)
    (prefix / "share" / "ament_index" / "resource_index" / "packages").mkdir(parents=True)
    (prefix / "share" / "ament_index" / "resource_index" / "packages" / PACKAGE).write_text("")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(prefix))
    assert resources.patterns_dir() == REPO / "patterns"


def test_setup_py_installs_every_tracked_data_file_where_resources_looks(monkeypatch):
    """colcon (setup.py install) and pip (the wheel) both install setup.py's data_files."""
    arguments: dict = {}
    monkeypatch.setattr(setuptools, "setup", lambda **kwargs: arguments.update(kwargs))
    monkeypatch.chdir(REPO)  # where pip and colcon run it
    runpy.run_path(str(REPO / "setup.py"))
    installed = {(target, Path(source).name) for target, sources in arguments["data_files"] for source in sources}
    for folder in ("patterns", "config", "launch"):
        assert tracked(folder), folder
        for name in tracked(folder):
            assert (f"share/{PACKAGE}/{folder}", name) in installed, f"{folder}/{name} is not installed"
    assert ("share/ament_index/resource_index/packages", PACKAGE) in installed
    assert (f"share/{PACKAGE}", "package.xml") in installed


# --- package.xml against the imports ----------------------------------------------------------
# Each third-party top-level import and its rosdep key (rosdistro's rosdep/base.yaml and python.yaml,
# or a released Jazzy package; checked against ros/rosdistro 8468e88, August 2026). None: no key
# exists, so package.xml says so in a comment and the README says how to install it.
ROSDEP_KEYS: dict[str, str | None] = {
    "rclpy": "rclpy", "ament_index_python": "ament_index_python",
    "launch": "launch", "launch_ros": "launch_ros",
    "builtin_interfaces": "builtin_interfaces", "diagnostic_msgs": "diagnostic_msgs",
    "geometry_msgs": "geometry_msgs", "rcl_interfaces": "rcl_interfaces", "rosgraph_msgs": "rosgraph_msgs",
    "sensor_msgs": "sensor_msgs", "std_msgs": "std_msgs", "std_srvs": "std_srvs",
    "visualization_msgs": "visualization_msgs", "lifecycle_msgs": "lifecycle_msgs", "tf2_msgs": "tf2_msgs",
    "tf2_ros": "tf2_ros",
    "numpy": "python3-numpy", "yaml": "python3-yaml", "matplotlib": "python3-matplotlib",
    "mpl_toolkits": "python3-matplotlib", "imageio": "python3-imageio", "PIL": "python3-pil",
    "tqdm": "python3-tqdm", "mujoco": "python3-mujoco-pip", "triangle": "python3-triangle-pip",
    "gymnasium": "python3-gymnasium-pip", "dynamixel_sdk": "dynamixel_sdk", "serial": "python3-serial",
    "cma": None, "numba": "python3-numba", "scipy": "python3-scipy", "rosbags": None, "cv2": "python3-opencv",
    # numba's compiler, which Debian's python3-numba depends on (sim.chunks links a symbol through it)
    "llvmlite": "python3-numba",
    # tests
    "pytest": "python3-pytest", "hypothesis": "python3-hypothesis", "setuptools": "python3-setuptools",
    "playwright": None, "mcap": None, "mcap_ros2": None,
}
# Depended on without an import of ours, with the reason.
INDIRECT = {
    "python3-serial": "Jazzy's dynamixel_sdk imports serial without declaring it",
    "python3-pytest-timeout": "pytest.ini's timeout option",
}


def third_party_imports(folder: Path, local: set[str]) -> dict[str, set[str]]:
    """Top-level modules imported by the .py files under ``folder`` that are neither the standard
    library nor ``local``: {module: {file, ...}}."""
    found: dict[str, set[str]] = {}
    for path in sorted(folder.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                if top not in sys.stdlib_module_names and top not in local:
                    found.setdefault(top, set()).add(path.relative_to(REPO).as_posix())
    return found


def package_depends(kind: str) -> set[str]:
    return {element.text.strip() for element in ET.parse(REPO / "package.xml").getroot().iter(kind)}


def keys_for(imports: dict[str, set[str]]) -> set[str]:
    unknown = {name: sorted(files) for name, files in imports.items() if name not in ROSDEP_KEYS}
    assert not unknown, f"imports without a rosdep key in ROSDEP_KEYS (add it there and to package.xml): {unknown}"
    return {key for name in imports if (key := ROSDEP_KEYS[name]) is not None}


def test_package_xml_exec_depends_match_what_the_code_imports():
    imports = third_party_imports(REPO / PACKAGE, {PACKAGE})
    for name, files in third_party_imports(REPO / "launch", set()).items():
        imports.setdefault(name, set()).update(files)
    needed = keys_for(imports)
    declared = package_depends("exec_depend")
    assert needed - declared == set(), "imported but not an exec_depend in package.xml"
    assert declared - needed - set(INDIRECT) == set(), "exec_depend that nothing imports"
    text = (REPO / "package.xml").read_text()
    readme = (REPO / "README.md").read_text()
    for name in imports:
        if ROSDEP_KEYS[name] is None:  # no key: said in package.xml and in the README's install steps
            assert name in text and name in readme, name


def test_package_xml_test_depends_match_what_the_tests_import():
    # the tests' own helpers, and the benches' (test_build_reuse checks against the benches' fresh builds)
    local = {PACKAGE} | {path.stem for folder in ("test", "bench") for path in (REPO / folder).glob("*.py")}
    needed = keys_for(third_party_imports(REPO / "test", local))
    declared = package_depends("test_depend")
    assert needed - declared - package_depends("exec_depend") == set(), "imported by tests but not a test_depend"
    assert declared - needed - set(INDIRECT) == set(), "test_depend that no test imports"


def test_the_license_file_is_the_one_package_xml_and_setup_py_declare():
    assert "Apache License" in (REPO / "LICENSE").read_text() and "Version 2.0" in (REPO / "LICENSE").read_text()
    assert package_depends("license") == {"Apache-2.0"}
    assert 'license="Apache-2.0"' in (REPO / "setup.py").read_text()


# --- the launch file, against a stand-in for Jazzy's launch API -------------------------------
class _Substitution:
    def perform(self, context: dict) -> str:
        raise NotImplementedError


def _perform(value, context: dict) -> str:
    if isinstance(value, _Substitution):
        return value.perform(context)
    if isinstance(value, (list, tuple)):
        return "".join(_perform(item, context) for item in value)
    assert isinstance(value, str), f"not a substitution: {value!r}"
    return value


class LaunchConfiguration(_Substitution):
    def __init__(self, variable_name, *, default=None):
        self.name, self.default = variable_name, default

    def perform(self, context):
        assert self.name in context, f"LaunchConfiguration('{self.name}') is not a declared argument"
        return context[self.name]


class EqualsSubstitution(_Substitution):
    def __init__(self, left, right):
        self.left, self.right = left, right

    def perform(self, context):
        return str(_perform(self.left, context) == _perform(self.right, context)).lower()


class IfElseSubstitution(_Substitution):
    def __init__(self, condition, if_value="", else_value=""):
        self.condition, self.if_value, self.else_value = condition, if_value, else_value

    def perform(self, context):
        return _perform(self.if_value if _as_bool(_perform(self.condition, context)) else self.else_value, context)


class PathJoinSubstitution(_Substitution):
    def __init__(self, substitutions):
        self.parts = list(substitutions)

    def perform(self, context):
        return os.path.join(*(_perform(part, context) for part in self.parts))


class FindPackageShare(_Substitution):
    def __init__(self, package):
        self.package = package

    def perform(self, context):
        assert _perform(self.package, context) == PACKAGE
        return str(resources.share_roots()[0])  # where this test's origami_ros has its data


def _as_bool(text: str) -> bool:
    assert text.lower() in ("true", "false", "1", "0"), f"not a boolean: {text!r}"
    return text.lower() in ("true", "1")


class IfCondition:
    def __init__(self, predicate_expression):
        self.expression = predicate_expression

    def evaluate(self, context) -> bool:
        return _as_bool(_perform(self.expression, context))


class ParameterValue:
    def __init__(self, value, *, value_type=None):
        self.value, self.value_type = value, value_type

    def perform(self, context):
        text = _perform(self.value, context)
        return _as_bool(text) if self.value_type is bool else self.value_type(text) if self.value_type else text


class DeclareLaunchArgument:
    def __init__(self, name, *, default_value=None, description=None, choices=None, **kwargs):
        assert not kwargs, kwargs
        self.name, self.default_value, self.description, self.choices = name, default_value, description, choices


# ExecuteProcess's keyword arguments a Node may pass on (launch 3.4, Jazzy); anything else is a typo
_EXECUTE_PROCESS_KWARGS = {"output", "condition", "emulate_tty", "respawn", "respawn_delay", "sigterm_timeout",
                           "sigkill_timeout", "additional_env", "cwd", "prefix", "log_cmd", "on_exit"}


class Node:
    def __init__(self, *, executable, package=None, name=None, namespace=None, exec_name=None, parameters=None,
                 remappings=None, ros_arguments=None, arguments=None, **kwargs):
        assert set(kwargs) <= _EXECUTE_PROCESS_KWARGS, set(kwargs) - _EXECUTE_PROCESS_KWARGS
        self.executable, self.package, self.name, self.namespace = executable, package, name, namespace
        self.parameters, self.condition = parameters or [], kwargs.get("condition")


class LaunchDescription:
    def __init__(self, initial_entities=None):
        self.entities = list(initial_entities or [])


# Only names that exist in Jazzy's launch and launch_ros (checked in ros2/launch and ros2/launch_ros,
# branch jazzy). LaunchConfigurationEquals is left out: deprecated since launch 1.1.0.
STAND_IN = {
    "launch": {"LaunchDescription": LaunchDescription},
    "launch.actions": {"DeclareLaunchArgument": DeclareLaunchArgument},
    "launch.conditions": {"IfCondition": IfCondition},
    "launch.substitutions": {"EqualsSubstitution": EqualsSubstitution, "IfElseSubstitution": IfElseSubstitution,
                             "LaunchConfiguration": LaunchConfiguration,
                             "PathJoinSubstitution": PathJoinSubstitution},
    "launch_ros": {},
    "launch_ros.actions": {"Node": Node},
    "launch_ros.parameter_descriptions": {"ParameterValue": ParameterValue},
    "launch_ros.substitutions": {"FindPackageShare": FindPackageShare},
}


@pytest.fixture
def launch_description(monkeypatch) -> LaunchDescription:
    for name, attributes in STAND_IN.items():
        module = types.ModuleType(name)
        module.__dict__.update(attributes)
        monkeypatch.setitem(sys.modules, name, module)
    spec = importlib.util.spec_from_file_location("origami_launch", resources.launch_dir() / "origami.launch.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.generate_launch_description()


def launch(description: LaunchDescription, **arguments: str) -> dict[str, tuple[list[str], dict, str]]:
    """What ``ros2 launch origami_ros origami.launch.py NAME:=VALUE ...`` would start:
    {executable: (parameter files, parameter values, node name)}."""
    declared = [e for e in description.entities if isinstance(e, DeclareLaunchArgument)]
    context: dict[str, str] = {}
    for argument in declared:
        value = arguments.pop(argument.name, None)
        context[argument.name] = value if value is not None else _perform(argument.default_value, context)
        assert argument.choices is None or context[argument.name] in argument.choices, argument.name
    assert not arguments, f"not declared: {sorted(arguments)}"
    started = {}
    for node in (e for e in description.entities if isinstance(e, Node)):
        if node.condition is None or node.condition.evaluate(context):
            files = [_perform(p, context) for p in node.parameters if not isinstance(p, dict)]
            values = {k: v.perform(context) if isinstance(v, ParameterValue) else v
                      for p in node.parameters if isinstance(p, dict) for k, v in p.items()}
            started[node.executable] = (files, values, node.name)
    return started


def test_the_launch_file_declares_params_file_and_use_sim_time(launch_description):
    names = {e.name for e in launch_description.entities if isinstance(e, DeclareLaunchArgument)}
    assert {"mode", "pattern", "preset", "port", "emulate", "namespace", "params_file", "use_sim_time"} <= names
    assert all(e.description for e in launch_description.entities if isinstance(e, DeclareLaunchArgument))


@pytest.mark.parametrize("pattern", [Path(n).stem for n in tracked("patterns")])
def test_the_launch_file_loads_each_mechanisms_installed_config(launch_description, pattern):
    started = launch(launch_description, pattern=pattern)
    assert list(started) == ["sim_node"]
    files, values, node_name = started["sim_node"]
    assert files == [str(resources.config_dir() / f"sim_{pattern}.yaml")] and Path(files[0]).is_file()
    assert node_name in yaml.safe_load(Path(files[0]).read_text())  # the file's key is this node's name
    assert values == {"pattern": pattern, "preset": "default", "use_sim_time": False}


def test_the_launch_file_in_hardware_mode_loads_the_motor_config(launch_description):
    started = launch(launch_description, mode="hardware", emulate="true", use_sim_time="true")
    assert list(started) == ["dynamixel_node"]
    files, values, node_name = started["dynamixel_node"]
    assert files == [str(resources.config_dir() / "dynamixel.yaml")]
    assert node_name in yaml.safe_load(Path(files[0]).read_text())
    assert values == {"port": "/dev/ttyUSB0", "emulate": True, "use_sim_time": True}


def test_the_launch_file_takes_a_params_file(launch_description, tmp_path):
    mine = tmp_path / "mine.yaml"
    started = launch(launch_description, pattern=str(tmp_path / "my_pattern.yaml"), params_file=str(mine))
    assert started["sim_node"][0] == [str(mine)]
    assert started["sim_node"][1]["pattern"] == str(tmp_path / "my_pattern.yaml")
