"""delay_estimator: the online loop-delay estimate of the altitude P loop as a ROS 2 node.

The node only translates messages and parameters for :mod:`altitude_control.online_delay`
(step detection, per-step fit of (3.106), combined estimate with a 95 % interval).

Subscribes
  ``sonar_height`` (sensor_msgs/Range, sensor-data QoS): the altitude; non-finite ranges
  (REP 117 ±inf, NaN) are dropped and counted. Timed by ``header.stamp`` (``stamp_source:=header``,
  default; a zero stamp or one more than ``max_stamp_skew`` s from the node clock falls back to
  the receipt time, counted) or by the receipt time (``stamp_source:=receipt``).
  ``altitude_setpoint`` (std_msgs/Float64): the setpoint of the observed loop, timed on receipt
  (plus the ``clock_correction`` in /diagnostics when the node clock runs behind the stamps).
  ``cmd_vel`` (geometry_msgs/Twist, optional): linear.z, the loop's vertical-speed command (in
  ``command_units``, the controller's ``output_units``; converted to m/s), gives
  the observed K_P (``use_observed_kp`` fits with it); all-zero Twists (auto-hover) are ignored.
Publishes
  ``delay_estimator/delay`` (std_msgs/Float64, s): the combined loop delay, on every new estimate
  (reliable, transient local: a late subscriber gets the latest).
  ``delay_estimator/estimate`` (diagnostic_msgs/DiagnosticArray, one status): delay, its standard
  error and 95 % interval, delay in samples, loop gain K_g and its interval, windows used, the
  last window's result, rejection and drop counters; on every fitted window (transient local).
  ``/diagnostics``: the same status every ``diagnostics_period`` s.
Fits run in one worker thread so the executor keeps receiving samples; their results are taken
up by a timer on the executor thread. Time: the ROS clock (``use_sim_time`` follows /clock; with
header stamps the node must run on the clock the stamps come from).
"""

from __future__ import annotations

import math
import statistics
import sys
from collections import deque
from concurrent.futures import ThreadPoolExecutor

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import Range
from std_msgs.msg import Float64

from robot_common import qos
from robot_common.node_runtime import from_time_msg, run_node
from robot_common.parameters import ParamSpec, load_node_spec

from altitude_control.online_delay import PARAMETERS, OnlineDelayEstimator, config_from_parameters

LATCHED = qos.STATE
RELIABLE = qos.RELIABLE

#: The estimator's parameters (:data:`altitude_control.online_delay.PARAMETERS`, one table).
ESTIMATOR_PARAMETERS = tuple(
    ParamSpec(name, default, description, low=low, high=high)
    for name, (default, description, low, high) in PARAMETERS.items()
)
#: The node's own parameters and its endpoints: ``node_specs/delay_estimator.yaml``.
SPEC = load_node_spec('altitude_control', 'delay_estimator').extended(before=ESTIMATOR_PARAMETERS)
STAMP_SOURCES = SPEC['stamp_source'].choices


class DelayEstimatorNode(Node):
    def __init__(self):
        super().__init__('delay_estimator')
        self.params = SPEC.declare(self, on_change=self._on_set_parameters)
        self.estimator = OnlineDelayEstimator(config_from_parameters(self.params))
        self.stamp_fallbacks = 0
        self.latencies: deque[float] = deque(maxlen=50)  # receipt time - stamp of the altitude [s]
        self.pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix='delay_fit')
        self.pending = []

        self.delay_pub = self.create_publisher(Float64, 'delay_estimator/delay', LATCHED)
        self.estimate_pub = self.create_publisher(DiagnosticArray, 'delay_estimator/estimate', LATCHED)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE)
        self.create_subscription(Range, 'sonar_height', self._on_range, qos.SENSOR)
        self.create_subscription(Float64, 'altitude_setpoint', self._on_setpoint, RELIABLE)
        self.create_subscription(Twist, 'cmd_vel', self._on_command, qos.SENSOR)
        self.results_timer = self.create_timer(0.05, self._collect_results)
        self.diag_timer = self.create_timer(self.params['diagnostics_period'], self._publish_diagnostics)
        cfg = self.estimator.config
        self.get_logger().info(
            f'delay_estimator ready: K_P {cfg.kp}, T_s {cfg.sample_time} s, saturation {cfg.saturation}, '
            f'window {cfg.window_length} s, min step {cfg.min_step} m, altitude time from '
            f'{self.params["stamp_source"]}'
        )

    # -- inputs -------------------------------------------------------------------------------
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _clock_correction(self) -> float:
        """How far the node clock runs behind the altitude stamps [s]: a message cannot arrive before
        it was stamped, so a negative receipt-minus-stamp latency is clock offset (e.g. a simulator
        that stamps a tick before it publishes that tick's /clock). Receipt times of setpoints and
        commands are shifted by it so that all three streams share the stamps' time line."""
        if self.params['stamp_source'] != 'header' or not self.latencies:
            return 0.0
        return max(0.0, -min(self.latencies))

    def _receipt_time(self) -> float:
        return self._now() + self._clock_correction()

    def _submit(self, windows):
        for w in windows:
            self.get_logger().info(
                f'step {w.index}: {w.setpoint_before:.3f} → {w.setpoint_after:.3f} m, '
                f'{len(w.t)} samples over {w.duration:.2f} s: fitting'
            )
            self.pending.append(self.pool.submit(self.estimator.fit, w))

    def _on_range(self, msg: Range):
        now = self._now()
        t = now
        if self.params['stamp_source'] == 'header':
            stamp = from_time_msg(msg.header.stamp)
            if stamp > 0.0 and abs(stamp - now) <= self.params['max_stamp_skew']:
                t = stamp
                self.latencies.append(now - stamp)
            else:
                self.stamp_fallbacks += 1
                t = now + self._clock_correction()
        before = self.estimator.dropped['altitude']
        self._submit(self.estimator.add_altitude(t, msg.range))
        if self.estimator.dropped['altitude'] != before:
            self.get_logger().warn(
                f'dropped altitude {msg.range} ({self.estimator.dropped["altitude"]} so far)', throttle_duration_sec=5.0
            )

    def _on_setpoint(self, msg: Float64):
        est = self.estimator
        dropped, unsettled, old = est.dropped['setpoint'], est.rejected['unsettled'], est.setpoint
        t = self._receipt_time()
        self._submit(est.add_setpoint(t, msg.data))
        if est.dropped['setpoint'] != dropped:
            self.get_logger().warn(f'dropped altitude setpoint {msg.data}')
        if est.rejected['unsettled'] != unsettled:
            assert old is not None  # a setpoint step is only judged unsettled against a previous setpoint
            error, age = est.settling(old, t)
            self.get_logger().warn(
                f'step {est.steps_detected} to {msg.data:.3f} m ignored: the loop had not settled within '
                f'{est.config.settle_tolerance} m of {old:.3f} m (max error {error:.3f} m over '
                f'{est.config.settle_time} s, latest altitude {age:.3f} s old)'
            )

    def _on_command(self, msg: Twist):
        values = (msg.linear.x, msg.linear.y, msg.linear.z, msg.angular.x, msg.angular.y, msg.angular.z)
        if all(v == 0.0 for v in values):
            return  # the auto-hover, not a command of the observed loop
        # the estimator works in m/s: a normalized command is a fraction of control_vz_max
        vz = msg.linear.z * (self.params['control_vz_max'] if self.params['command_units'] == 'normalized' else 1.0)
        self.estimator.add_command(self._receipt_time(), vz)

    # -- parameters ---------------------------------------------------------------------------
    def _on_set_parameters(self, parameters):
        merged = dict(self.params)
        merged.update({p.name: p.value for p in parameters})
        try:
            config = config_from_parameters(merged)
        except (ValueError, TypeError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self.params = merged
        if any(p.name in PARAMETERS for p in parameters):
            # a changed loop model invalidates the windows seen: start a new estimate, keep the counters
            old = self.estimator
            self.estimator = OnlineDelayEstimator(config)
            self.estimator.dropped, self.estimator.rejected = old.dropped, old.rejected
            self.estimator.received = old.received
            self.estimator.steps_detected, self.estimator.windows_fitted = old.steps_detected, old.windows_fitted
            self.pending.clear()
            self.get_logger().info('estimator settings changed: estimate restarted')
        if any(p.name == 'diagnostics_period' for p in parameters):
            self.diag_timer.cancel()
            self.destroy_timer(self.diag_timer)
            self.diag_timer = self.create_timer(self.params['diagnostics_period'], self._publish_diagnostics)
        return SetParametersResult(successful=True)

    # -- results ------------------------------------------------------------------------------
    def _collect_results(self):
        done = [f for f in self.pending if f.done()]
        if not done:
            return
        self.pending = [f for f in self.pending if not f.done()]
        for future in done:
            result = future.result()
            estimate = self.estimator.incorporate(result)
            fit = result.fit
            detail = (
                f'T_d {fit.delay:.4f} s, K_g {fit.gain:.3f}, fit {fit.fit_percent:.1f} %'
                if fit is not None and math.isfinite(fit.delay)
                else 'no fit'
            )
            self.get_logger().info(f'step {result.index}: {result.reason} ({detail})')
            if result.accepted and estimate is not None:
                self.delay_pub.publish(Float64(data=float(estimate.delay)))
                lo, hi = estimate.delay_ci95
                self.get_logger().info(
                    f'estimate: T_d = {estimate.delay:.4f} s (95 % [{lo:.4f}, {hi:.4f}]), '
                    f'K_g = {estimate.gain:.3f}, {estimate.windows_used} window(s)'
                )
            self.estimate_pub.publish(self._array())

    def _status(self) -> DiagnosticStatus:
        summary = self.estimator.summary()
        summary['stamp_fallbacks'] = self.stamp_fallbacks
        if self.latencies:
            summary['altitude_latency'] = statistics.median(self.latencies)
            summary['clock_correction'] = self._clock_correction()
        summary['kp'] = self.estimator.config.kp
        e = self.estimator.estimate
        if e is None:
            level, message = DiagnosticStatus.WARN, 'no estimate yet: waiting for a setpoint step'
            if self.estimator.collecting:
                message = 'collecting a step response'
        else:
            level = DiagnosticStatus.OK
            message = (
                f'T_d = {e.delay:.3f} s (95 % [{e.delay_ci95[0]:.3f}, {e.delay_ci95[1]:.3f}]), '
                f'{e.windows_used} window(s)'
            )
        status = DiagnosticStatus(
            level=level,
            name=f'{self.get_fully_qualified_name()}: loop delay estimate',
            hardware_id='altitude_loop',
            message=message,
        )
        status.values = [
            KeyValue(key=k, value=(f'{v:.9g}' if isinstance(v, float) else str(v))) for k, v in summary.items()
        ]
        return status

    def _array(self) -> DiagnosticArray:
        array = DiagnosticArray(status=[self._status()])
        array.header.stamp = self.get_clock().now().to_msg()
        return array

    def _publish_diagnostics(self):
        self.diag_pub.publish(self._array())

    def on_shutdown(self):
        self.pool.shutdown(wait=False, cancel_futures=True)
        e = self.estimator.estimate
        self.get_logger().info(
            'delay_estimator stopped: '
            + (f'T_d = {e.delay:.4f} s over {e.windows_used} window(s)' if e is not None else 'no estimate')
        )


def main(args=None):
    sys.exit(run_node(DelayEstimatorNode, args=args, spec=SPEC))


if __name__ == '__main__':
    main()
