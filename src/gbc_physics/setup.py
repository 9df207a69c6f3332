from setuptools import find_packages, setup

package_name = "gbc_physics"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="GBC maintainers",
    maintainer_email="gbc-maintainers@example.com",
    description="Does the grasp hold? Hand and object simulated in MuJoCo: close, squeeze, lift, shake, six gravity directions",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [],
    },
)
