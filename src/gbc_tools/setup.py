import runpy
from pathlib import Path

from setuptools import find_packages, setup

package_name = "gbc_tools"
# One console script per node, from the node table (a file that imports nothing).
table = runpy.run_path(str(Path(__file__).resolve().parent / package_name / "node_table.py"))
node_scripts = [f"{table['executable'](name)} = gbc_tools.nodes:console_main" for name in table["NODES"]]

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["**/*.json", "**/*.pt", "**/*.npz", "**/*.ply"]},
    include_package_data=True,
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="GBC maintainers",
    maintainer_email="gbc-maintainers@example.com",
    description="Composition root of GBC: the offline pipeline, the full-grasp service, the node table and suite launcher, the gbc command line, bags, pictures and training-data tools.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            # Each through a main that sets up Ctrl-C handling before its heavy imports.
            "gbc = gbc_tools.cli:console_main",
            "suite = gbc_tools.cli:suite_console_main",
            *node_scripts,
        ],
    },
)
