/**
 * A running quantile of a stream of numbers (the online foot clean-up's floor estimates) in fixed memory and
 * bounded work per sample: a histogram of `bins` bins of `step` (cm) centred on the first sample, values beyond
 * its ends counted in the end bins, and a cursor on the bin that holds the element of rank floor(q (n - 1)) of
 * the n samples so far (the rank rule of the metrics' floor, src/metrics `floorAt`), moved as samples come (by
 * at most the bins between two samples' ranks, a few in practice).
 *
 * `value()` is that bin's upper edge: never below the exact quantile of the samples, at most `step` above it
 * (for samples within the histogram's range). `skipLowest` k > 0 keeps the rank at k or more once there are
 * more than k samples, so that k glitched samples cannot set a low quantile of a few (the rule's rank is 0,
 * the minimum, until 1 / q samples have come).
 */
export class RunningQuantile {
  private readonly count: Uint32Array;
  private lo = 0;
  private n = 0;
  private c = 0; // the cursor's bin
  private below = 0; // samples in bins < c

  /**
   * @param q the quantile, 0..1
   * @param step bin width (the value's resolution)
   * @param bins bins in all; the range is bins x step about the first sample
   * @param skipLowest the smallest rank once there are more samples (default 0: the rule's rank)
   */
  constructor(private readonly q: number, private readonly step = 0.05, private readonly bins = 16384, private readonly skipLowest = 0) {
    if (!(q >= 0 && q <= 1)) throw new RangeError(`RunningQuantile: q must be in 0..1, got ${q}`);
    if (!(step > 0) || !(bins >= 2 && Number.isInteger(bins))) throw new RangeError('RunningQuantile: step must be > 0 and bins an integer >= 2');
    this.count = new Uint32Array(bins);
  }

  /** Samples so far. */
  get size(): number { return this.n; }

  /** Forget every sample. */
  reset(): void {
    this.count.fill(0);
    this.n = 0; this.c = 0; this.below = 0;
  }

  /** Add one finite sample. */
  add(v: number): void {
    if (this.n === 0) this.lo = v - (this.bins / 2) * this.step;
    const i = Math.min(this.bins - 1, Math.max(0, Math.floor((v - this.lo) / this.step)));
    this.count[i]++;
    this.n++;
    if (this.n === 1) { this.c = i; this.below = 0; return; }
    if (i < this.c) this.below++;
    const k = Math.max(Math.floor(this.q * (this.n - 1)), Math.min(this.skipLowest, this.n - 1));
    const cnt = this.count;
    while (this.below > k) { this.c--; this.below -= cnt[this.c]; }
    while (this.below + cnt[this.c] <= k) { this.below += cnt[this.c]; this.c++; }
  }

  /** The quantile of the samples so far (the upper edge of its bin); NaN before the first sample. */
  value(): number {
    return this.n ? this.lo + (this.c + 1) * this.step : NaN;
  }
}
