"""The generated hardware seen from the host: codecs, bus drivers, testbenches, the runner.

- :mod:`~sim.hardware.codec`: the RAM image (map words, value words) and the host-register
  fields of ``hdl/host.py``, packed and unpacked in one place;
- :mod:`~sim.hardware.amaranth_host`: the host-bus driver for Amaranth's simulator;
- :mod:`~sim.hardware.testbench_top`, :mod:`~sim.hardware.testbench_array`: cocotb testbenches
  of the whole design and of the one-block array;
- :mod:`~sim.hardware.job`: the host's planning job over any transport;
- :mod:`~sim.hardware.uart`, :mod:`~sim.hardware.testbench_uart`: the transport over the UART
  bridge (cocotb UART model, pyserial) and the cocotb bench of the design behind it;
- :mod:`~sim.hardware.runner`: builds a design for Icarus or Verilator (cached), runs the
  testbench on a problem, and holds the answers against the golden model.
"""
