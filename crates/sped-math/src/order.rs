//! Renumbering per-particle arrays.

/// Put `v` in a new order: element `k` becomes what element `order[k]`
/// was. An array of another length than `order` (one left empty, sized
/// afresh where it is next written) is left as it is.
///
/// ```
/// let mut v = vec![10, 11, 12];
/// sped_math::order::permute(&mut v, &[2, 0, 1]);
/// assert_eq!(v, [12, 10, 11]);
/// let mut empty: Vec<f64> = Vec::new();
/// sped_math::order::permute(&mut empty, &[2, 0, 1]);
/// assert!(empty.is_empty());
/// ```
pub fn permute<T: Copy>(v: &mut Vec<T>, order: &[usize]) {
    if v.len() == order.len() {
        *v = order.iter().map(|&k| v[k]).collect();
    }
}
