"""Packaging of msl_sim (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "msl_sim"

# Console scripts: one line per entry point, "name = module:function".
ENTRY_POINTS: list[str] = [
    "msl-sim = msl_sim.sim_node:main",
    "msl-mission = msl_sim.mission:main",
    "msl-scenario = msl_sim.scenario_cli:main",
    "msl-bag = msl_sim.bag.cli:main",
]

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/scenarios", glob("scenarios/*.yaml")),
    ],
    package_data={PACKAGE: ["data/*", "data/**/*"]},
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="MSL maintainers",
    maintainer_email="maintainers@msl-robotics.org",
    description=(
        "Scenario files and validation, the vectorised world model, the simulator node "
        "with its referee, MCAP record/play/info tools, the scenario families and the "
        "mission launcher."
    ),
    license="Apache-2.0",
    entry_points={"console_scripts": ENTRY_POINTS},
)
