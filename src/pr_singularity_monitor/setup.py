"""ament_python package: console entry points are installed under lib/<pkg> for `ros2 run`."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "pr_singularity_monitor"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={f"{PACKAGE}.kinematics": ["geometry.yaml"],
                  f"{PACKAGE}.dashboard": ["static/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", [f"{PACKAGE}/kinematics/geometry.yaml", *glob("config/*.yaml")]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="pr-singularity-monitor maintainers",
    maintainer_email="maintainers@pr-singularity-monitor.org",
    description="Type II singularity monitor for the 3UPS+RPU knee-rehabilitation robot.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            f"indices = {PACKAGE}.cli:indices_main",
            f"demo = {PACKAGE}.cli:demo_main",
            f"make-bags = {PACKAGE}.cli:make_bags_main",
            f"analyze = {PACKAGE}.cli:analyze_main",
            f"calibrate = {PACKAGE}.cli:calibrate_main",
            f"verify = {PACKAGE}.cli:verify_main",
            f"check-trajectory = {PACKAGE}.cli:check_trajectory_main",
            f"plot = {PACKAGE}.cli:plot_main",
            f"report = {PACKAGE}.cli:report_main",
            f"fk = {PACKAGE}.cli:fk_main",
            f"bench = {PACKAGE}.cli:bench_main",
            f"import-motive = {PACKAGE}.cli:import_motive_main",
            f"import-pr4dof = {PACKAGE}.cli:import_pr4dof_main",
            f"import-geometry = {PACKAGE}.cli:import_geometry_main",
            f"design-check = {PACKAGE}.cli:design_check_main",
            f"monitor = {PACKAGE}.nodes.monitor:main",
            f"replay = {PACKAGE}.nodes.replay:main",
            f"dashboard = {PACKAGE}.nodes.dashboard:main",
            f"incident_recorder = {PACKAGE}.nodes.incident_recorder:main",
        ],
    },
)
