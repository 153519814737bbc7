"""From a design to parts a builder can make: springs, loads, drawings, bill of materials."""
