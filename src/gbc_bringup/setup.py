from glob import glob

from setuptools import setup

package_name = "gbc_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=[],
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
    description="Launch files, parameter YAML and RViz configuration of the GBC suite.",
    license="Apache-2.0",
)
