"""The command lines `ros2 launch` would run for launch_scripts/lander.launch.py and
sim.launch.xml, with each launch argument at its default (PyPI has no `launch`, so this
plays launch_ros's part): the executable, the node's arguments, then `--ros-args` with the node's own ROS arguments
(its enclave), `-r
__node:=NAME -r __ns:=/NAMESPACE --params-file FILE`, the file holding the node's parameters
under `/**`, as launch_ros writes it; a process that is no node (ExecuteProcess) as it is. Prints one JSON list per node; argv[1] is a folder for
the parameter files."""
import importlib.util
import json
import os
import re
import sys
import types
import xml.etree.ElementTree as ET

import yaml

ROOT = os.path.realpath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir))
OUT = sys.argv[1]


def command_line(executable, name, namespace, arguments, parameters, ros_arguments):
    path = os.path.join(OUT, f"{len(nodes)}-{namespace}-{name}.yaml")
    with open(path, "w") as f:
        yaml.safe_dump({"/**": {"ros__parameters": parameters}}, f)
    return [executable, *arguments, "--ros-args", *ros_arguments, "-r", f"__node:={name}",
            "-r", f"__ns:=/{namespace}", "--params-file", path]


# lander.launch.py, against stand-ins for the launch_ros API it uses.
defaults, nodes = {}, []


class LaunchConfiguration:
    def __init__(self, name):
        self.name = name


def resolve(value):
    # launch_ros reads a substituted parameter value as YAML.
    return yaml.safe_load(defaults[value.name]) if isinstance(value, LaunchConfiguration) else value


def text(value):
    return defaults[value.name] if isinstance(value, LaunchConfiguration) else value


def declare(name, default_value, description):
    defaults[name] = default_value


def process(cmd, output):
    # Not a node: run as it is, without ROS arguments.
    pending.append({"cmd": cmd})


def node(**kwargs):
    # Substitutions are performed when the launch runs, after every argument is declared.
    pending.append(kwargs)


pending = []


stubs = {
    "launch": types.SimpleNamespace(LaunchDescription=list),
    "launch.actions": types.SimpleNamespace(DeclareLaunchArgument=declare, ExecuteProcess=process),
    "launch.substitutions": types.SimpleNamespace(LaunchConfiguration=LaunchConfiguration),
    "launch_ros.actions": types.SimpleNamespace(Node=node),
}
sys.modules.update(stubs)
sys.modules["launch_ros"] = types.SimpleNamespace(actions=stubs["launch_ros.actions"])
spec = importlib.util.spec_from_file_location("lander_launch", os.path.join(ROOT, "launch_scripts/lander.launch.py"))
module = importlib.util.module_from_spec(spec)
spec.loader.exec_module(module)
module.generate_launch_description()
for n in pending:
    if "cmd" in n:
        nodes.append([text(a) for a in n["cmd"]])
        continue
    params = {k: resolve(v) for d in n["parameters"] for k, v in d.items()}
    arguments = [text(a) for a in n["arguments"]]
    ros_arguments = [text(a) for a in n.get("ros_arguments", [])]
    nodes.append(command_line(n["executable"], n["name"], n["namespace"], arguments, params, ros_arguments))

# sim.launch.xml: $(var NAME) at the argument defaults, $(dirname) the file's folder.
xml_path = os.path.join(ROOT, "launch_scripts/sim.launch.xml")
tree = ET.parse(xml_path).getroot()
args = {a.get("name"): a.get("default") for a in tree.findall("arg")}


def substitute(s):
    s = s.replace("$(dirname)", os.path.dirname(xml_path))
    return re.sub(r"\$\(var (\w+)\)", lambda m: args[m.group(1)], s)


for n in tree.findall("node"):
    params = {p.get("name"): yaml.safe_load(substitute(p.get("value"))) for p in n.findall("param")}
    nodes.append(command_line(substitute(n.get("exec")), n.get("name"), n.get("namespace"),
                              substitute(n.get("args")).split(), params, substitute(n.get("ros_args", "")).split()))

for line in nodes:
    print(json.dumps(line))
