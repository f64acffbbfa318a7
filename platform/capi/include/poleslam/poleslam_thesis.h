/* poleslam/poleslam_thesis.h: the 2013 thesis's own interface (libpoleslam_thesis.so), a drop-in
 * for the LabVIEW program that called the thesis's DLL (M. Rossi, Zagreb 2013, Appendix A:
 * `init`, `SLAM`, `withoutMeasurements`, `freeP`). Same names, argument order, types and units as
 * the thesis; the algorithm is PoleSLAM's thesis mode (docs/thesis_mode.md) on the CPU backend.
 *
 * Units are the thesis's: angles in radians, lengths in CENTIMETRES (pCent, the ranges in me),
 * the loop period in seconds.
 *
 * The thesis's interface has no handle: there is one filter per process, made by init() and
 * released by freeP(). Calls are serialised by a lock (LabVIEW may call from any thread). On
 * Linux the calling convention is the platform's (the thesis's __cdecl is the Windows spelling).
 *
 * Configuration beyond the particle count (the thesis had none): the environment variable
 * POLESLAM_THESIS_CONFIG, read by init(), holds settings as for poleslam_create (poleslam.h), e.g.
 * "mount_x_m=0.20; max_range_m=8". Defaults: the thesis's robot and start, i.e. mode thesis,
 * wheel radius 10 cm, track 53 cm, laser 49 cm ahead of the axle centre (mount_x_m=0.49), start
 * pose (0, 0, pi/2), the filter's other defaults.
 */
#ifndef POLESLAM_POLESLAM_THESIS_H
#define POLESLAM_POLESLAM_THESIS_H

#if defined(_WIN32)
#define POLESLAM_THESIS_API __declspec(dllexport)
#else
#define POLESLAM_THESIS_API __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
extern "C" {
#endif

/** Creates the filter with n particles (any previous one is released first).
 * @return 1 on success (the thesis always returned 1); 0 on failure: n < 1, or a bad
 *   POLESLAM_THESIS_CONFIG (see poleslam_thesis_last_error()). */
POLESLAM_THESIS_API int init(int n);

/** One iteration of the thesis's main loop: motion, then the scan taken at its end.
 * pCent      out, 3 floats: the estimate {theta [rad], x [cm], y [cm]} (this order: the thesis's
 *            `center` struct). NaN in all three when no filter exists (init() not called or
 *            failed).
 * fiR, fiL   in: rotation of the right and the left wheel since the previous call [rad at the
 *            wheel, positive forward]. Note the order: right first.
 * period     in: time since the previous call [s]. The thesis passed it and never used it; here
 *            it only advances the estimate's time stamp (<= 0 or not finite: +1 us).
 * iteration  in: the LabVIEW loop's iteration counter. The thesis used it as the clock of
 *            landmark pruning (a landmark's last-seen iteration); this filter counts its own
 *            scans for that, so `iteration` is not used (any value is accepted).
 * nM         in: the number of measurements in me (0: the scan saw no pole).
 * me         in, 2*nM floats: the scan's poles as pairs {bearing [rad], range [cm]}, bearing
 *            from the laser's x axis (counter-clockwise positive), range from the laser. May be
 *            NULL when nM is 0. Beyond the filter's per-scan capacity (32) the rest are dropped.
 * l          not used: the thesis's listing declares it and never reads or writes it (the
 *            LabVIEW program passes an array); it is neither read nor written here either.
 * Bad input (NaN, nM < 0, me NULL with nM > 0) skips the scan and leaves the estimate as the
 * motion left it (see poleslam_thesis_last_error()). */
POLESLAM_THESIS_API void SLAM(float* pCent, float fiR, float fiL, float period,
                              unsigned long iteration, int nM, float* me, float* l);

/** The thesis's odometry-only iteration (no scan arrived): motion only; arguments as for SLAM. */
POLESLAM_THESIS_API void withoutMeasurements(float* pCent, float fiR, float fiL, float period);

/** Releases the filter. `input` is not used (nor was it by the thesis). */
POLESLAM_THESIS_API void freeP(int input);

/** Not in the thesis: what the last failing call reported ("" when none). Valid until the next
 * call into this library. */
POLESLAM_THESIS_API const char* poleslam_thesis_last_error(void);

#ifdef __cplusplus
}
#endif

#endif /* POLESLAM_POLESLAM_THESIS_H */
