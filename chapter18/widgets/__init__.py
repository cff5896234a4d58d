"""Widgets: be DAgger's expert (``LabellingWidget``), drive the car (``DrivingWidget``)."""
