"""Vehicles: what drives a plan, and the optimum each start is held to (:mod:`nogo.vehicles.base`). The
built-ins are registered here: ``free`` and ``turn-limited`` (continuous paths, planned whole) and ``step`` (the
paper's vehicle, driven a step at a time)."""

from nogo.vehicles.base import VEHICLES, Reference, Vehicle, path_vehicles, register_vehicle, vehicle
from nogo.vehicles.free import FreeVehicle
from nogo.vehicles.step_entry import StepVehicleEntry
from nogo.vehicles.turn_limited import TurnLimitedVehicle

register_vehicle(FreeVehicle())
register_vehicle(TurnLimitedVehicle())
register_vehicle(StepVehicleEntry())

__all__ = ["VEHICLES", "FreeVehicle", "Reference", "StepVehicleEntry", "TurnLimitedVehicle", "Vehicle",
           "path_vehicles", "register_vehicle", "vehicle"]
