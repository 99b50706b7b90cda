"""Packaging of msl_localization (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "msl_localization"

# Console scripts: one line per entry point, "name = module:function".
ENTRY_POINTS: list[str] = [
    "msl-locbench = msl_localization.locbench:main_cli",
    "localization-node = msl_localization.localization_node:main",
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
    description=(
        "Particle filters (standard, double, triple, preprocessed+triple, KLD) and the "
        "localization node."
    ),
    license="Apache-2.0",
    entry_points={"console_scripts": ENTRY_POINTS},
)
