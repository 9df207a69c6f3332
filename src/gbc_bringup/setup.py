from glob import glob

from setuptools import find_packages, setup

package_name = "gbc_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["**/*.json", "**/*.pt", "**/*.npz", "**/*.ply"]},
    include_package_data=True,
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        (f"share/{package_name}/launch", glob("launch/*.py")),
        (f"share/{package_name}/config", glob("config/*.yaml")),
        (f"share/{package_name}/rviz", glob("rviz/*.rviz")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="GBC maintainers",
    maintainer_email="gbc-maintainers@example.com",
    description="Composition root of GBC: the gbc command line, the full-grasp service, the suite launcher, bags, launch files, parameters and RViz config.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            # Each through a main that sets up Ctrl-C handling before its heavy imports.
            "gbc = gbc_bringup.cli:console_main",
            "plan_grasp_service = gbc_bringup.nodes:plan_grasp_service",
            "suite = gbc_bringup.cli:suite_console_main",
            "markers_node = gbc_bringup.nodes:markers",
        ],
    },
)
