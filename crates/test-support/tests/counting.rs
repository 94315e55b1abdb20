//! The thread-counting allocator counts exactly the calling thread's allocations.

use std::hint::black_box;

use armdyn_test_support::{ThreadCounting, allocations_during, thread_allocations};

#[global_allocator]
static GLOBAL: ThreadCounting = ThreadCounting;

#[test]
fn counts_the_calling_threads_allocations() {
    // One allocation, one reallocation to grow it; the free counts nothing.
    let n = allocations_during(|| {
        let mut v: Vec<u64> = black_box(Vec::with_capacity(1));
        v.push(1);
        v.reserve_exact(100);
        black_box(&v);
    });
    assert_eq!(n, 2);
    assert_eq!(allocations_during(|| black_box(())), 0);
    // Another thread counts its own: a thousand allocations there are not this thread's.
    let before = thread_allocations();
    let there = std::thread::scope(|s| {
        s.spawn(|| {
            allocations_during(|| {
                for _ in 0..1000 {
                    black_box(vec![0u8; 64]);
                }
            })
        })
        .join()
        .unwrap()
    });
    assert_eq!(there, 1000);
    // Spawning the thread costs this one a few allocations of its own.
    let here = thread_allocations() - before;
    assert!(here < 100, "{here}");
}
