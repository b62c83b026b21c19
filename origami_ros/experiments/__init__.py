"""The hardware experiment loop: bags, trials, tracking, comparison with simulation, calibration.

The core modules (``bag``, ``trial``, ``motion``, ``compare``, ``calibrate``, ``track``) import no
rclpy and run under plain pytest; ``session`` is the ROS shell that drives the nodes of a trial.
"""
