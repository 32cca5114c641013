"""ament_python package balance_estimation.

On a full ROS 2 install, `colcon build` runs this with setup.cfg's [develop]/[install]
sections, which put the console scripts in lib/balance_estimation/ (where `ros2 run` looks).
Here (ROS 2 from PyPI) `tools/bootstrap.sh` installs it editable into the venv and
`tools/install_ament.py` lays out the same ament tree from DATA_FILES and CONSOLE_SCRIPTS.
"""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "balance_estimation"

# Executables: `ros2 run balance_estimation <name>` (nodes) and command-line tools.
CONSOLE_SCRIPTS = [
    # ROS 2 nodes
    "estimator_node = balance_estimators.nodes.estimator_node:main",
    "sim_bridge = sim_bridge.node:main",
    "gait_node = balance_estimators.nodes.gait_node:main",
    "tracking_node = balance_estimators.nodes.tracking_node:main",
    "gain_optimizer_node = balance_estimators.nodes.gain_optimizer_node:main",
    "bag_recorder = balance_estimators.nodes.recorder_node:main",
    "bag_replay = balance_estimators.nodes.replay_node:main",
    # command-line tools
    "balance-demo = balance_estimators.demo:main",
    "balance-gains = balance_estimators.gains.cli:main",
    "balance-analyze = balance_estimators.bags.analyze:main",
    "balance-campaign = balance_estimators.gait.campaign:main",
]

DATA_FILES = [
    ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
    (f"share/{PACKAGE}", ["package.xml"]),
    (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml") + glob("config/*.json"))),
    (f"share/{PACKAGE}/launch", sorted(glob("launch/*.launch.py"))),
    (f"share/{PACKAGE}/models", sorted(glob("sim_bridge/models/*.xml"))),
]

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(
        include=["balance_estimators", "balance_estimators.*", "sim_bridge", "sim_bridge.*"]
    ),
    package_data={
        "balance_estimators": ["py.typed", "data/*"],
        "sim_bridge": ["py.typed", "models/*.xml", "models/*.md"],
    },
    data_files=DATA_FILES,
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="balance_estimation maintainers",
    maintainer_email="balance-estimation@example.com",
    description="Online balance estimation (ICP, DCM, FPE, 3D FPE, GFPE, SFPE), gait, gains and bags for legged robots",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": CONSOLE_SCRIPTS},
)
