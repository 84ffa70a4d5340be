"""ament_python package of the freefall rig's operator console: a local web page bridged to the rig's topics."""

from glob import glob

from setuptools import find_packages, setup

package_name = "freefall_console"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["static/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/static", glob(f"{package_name}/static/*")),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # `colcon test` runs test/ with pytest
    zip_safe=False,
    maintainer="freefall rig team",
    maintainer_email="freefall-rig@example.com",
    description="Operator console of the freefall rig: gear lights, live signals, handle, flight condition, faults.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["console_node = freefall_console.node:main"]},
)
