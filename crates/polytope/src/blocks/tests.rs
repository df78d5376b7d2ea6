use super::*;
use faer::mat;

#[test]
fn partitions_are_canonical_whatever_the_order_of_merges() {
    let mut a = Partition::singletons(5);
    a.union(4, 2);
    a.union(2, 0);
    let mut b = Partition::singletons(5);
    b.union(0, 2);
    b.union(0, 4);
    assert_eq!(a.labels(), b.labels());
    assert_eq!(a.labels(), vec![0, 1, 0, 2, 0]);
    assert_eq!(a.count(), 3);
    assert_eq!(a.groups(), vec![vec![0, 2, 4], vec![1], vec![3]]);
    let mut c = Partition::singletons(5);
    c.join_labels(&[7, 3, 7, 3, 9]);
    assert_eq!(c.labels(), vec![0, 1, 0, 1, 2]);
    assert_eq!(Partition::whole(3).labels(), vec![0, 0, 0]);
    assert_eq!(Partition::from_labels(&[2, 2, 1]).labels(), vec![0, 0, 1]);
}

#[test]
fn images_follow_the_rows_that_touch_a_block() {
    // Rows 0 and 2 read coordinate 0, row 1 reads coordinate 1, row 3 is zero.
    let m = mat![[1.0, 0.0], [0.0, 2.0], [-1.0, 0.0], [0.0, 0.0]];
    assert_eq!(image_blocks(m.as_ref(), Some(&[0, 1])), vec![0, 1, 0, 2]);
    // One inner block: every non-zero row is coupled, a zero row is not.
    assert_eq!(image_blocks(m.as_ref(), None), vec![0, 0, 0, 1]);
    // Inner blocks joined by a row that reads both.
    let m = mat![[1.0, 0.0, 0.0], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]];
    assert_eq!(image_blocks(m.as_ref(), Some(&[0, 1, 2])), vec![0, 1, 1]);
    // -0.0 is a structural zero.
    let m = mat![[1.0, -0.0], [0.0, 1.0]];
    assert_eq!(image_blocks(m.as_ref(), Some(&[0, 1])), vec![0, 1]);
}
