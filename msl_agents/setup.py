"""Packaging of msl_agents (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "msl_agents"

# Console scripts: one line per entry point, "name = module:function".
ENTRY_POINTS: list[str] = [
    "msl-optbench = msl_agents.optbench:main",
    "msl-train = msl_agents.training.train:main",
    "scripted-driver = msl_agents.scripted_driver:main",
    "search-agent = msl_agents.search_agent.node:main",
    "msl-benchmark = msl_agents.benchmark.cli:main",
    # the node container lives in msl_runtime (msl_interfaces builds no entry points)
    "msl-container = msl_runtime.container:main",
]

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/policies", glob("policies/*.json")),
    ],
    package_data={PACKAGE: ["data/*", "data/**/*"]},
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="MSL maintainers",
    maintainer_email="maintainers@msl-robotics.org",
    description=(
        "Metaheuristics (GA, POLY, CK, SA, PSO, hybrid), NSGA-II, the 30 benchmark "
        "functions, evolved search networks and the search-agent node."
    ),
    license="Apache-2.0",
    entry_points={"console_scripts": ENTRY_POINTS},
)
