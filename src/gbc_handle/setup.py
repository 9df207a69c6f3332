from setuptools import find_packages, setup

package_name = "gbc_handle"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["**/*.json", "**/*.pt", "**/*.npz"]},
    include_package_data=True,
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="GBC maintainers",
    maintainer_email="gbc-maintainers@example.com",
    description="Neural-network choice of the natural grasping component (handle) of an object (paper section 5).",
    license="Apache-2.0",
)
