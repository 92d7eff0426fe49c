# Copyright 2026 pr-singularity-monitor maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Declaring parameters with descriptors (units, ranges) and reading them back typed."""

from __future__ import annotations

import typing

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node

from ..errors import ConfigError


class ParameterSpec(typing.NamedTuple):
    name: str
    default: typing.Any
    description: str
    min_value: float | None = None
    max_value: float | None = None


def declare_all(node: Node, specs: typing.Iterable[ParameterSpec]) -> dict[str, typing.Any]:
    """
    Declare every parameter read-only with its descriptor; return name -> value.

    A value outside its range or of the wrong type raises ConfigError naming the parameter.
    """
    specs = list(specs)
    declared = []
    for spec in specs:
        descriptor = ParameterDescriptor(description=spec.description, read_only=True)
        if spec.min_value is not None and isinstance(spec.default, float):
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=float(spec.min_value), to_value=float(spec.max_value), step=0.0)]
        elif spec.min_value is not None and isinstance(spec.default, int):
            descriptor.integer_range = [IntegerRange(
                from_value=int(spec.min_value), to_value=int(spec.max_value), step=1)]
        declared.append((spec.name, spec.default, descriptor))
    try:
        # One call for all: rclpy validates and sets them in one atomic step.
        params = node.declare_parameters('', declared)
    except (InvalidParameterValueException, InvalidParameterTypeException) as err:
        raise ConfigError(f'parameter {err}') from err
    return {param.name: param.value for param in params}
