"""Packaging of msl_planner (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "msl_planner"

# Console scripts: one line per entry point, "name = module:function".
ENTRY_POINTS: list[str] = [
    "msl-qlearn = msl_planner.qlearn_cli:main",
    "mdp-agent = msl_planner.mdp_agent_node:main",
]

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    ],
    package_data={PACKAGE: ["data/*", "data/**/*"]},
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="MSL maintainers",
    maintainer_email="maintainers@msl-robotics.org",
    description="Grid MDPs, value iteration, Q-learning and the MDP-agent node.",
    license="Apache-2.0",
    entry_points={"console_scripts": ENTRY_POINTS},
)
